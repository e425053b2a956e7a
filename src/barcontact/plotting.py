"""Paper-style figures from a Result (matplotlib, Agg back end).  [stub: signatures]

All functions take a :class:`barcontact.results.Result` and return a matplotlib Figure
(or draw into ``ax`` when given).  They never solve anything.
"""


def plot_deformed(result, step=-1, scale=1.0, ax=None, title=None):
    """Deformed mesh at a stored step, the obstacle, and the interface traction arrows
    (normal + tangential) from the contact surface, coloured by status (stick, slip,
    separated) with a legend, in the style of the paper's Figs 5-10."""
    raise NotImplementedError


def plot_profiles(result, step=-1):
    """Pressure p and tangential traction ξ (with ±μp) along x at a stored step."""
    raise NotImplementedError


def plot_status_map(result):
    """Status (separated / stick / slip) over x (horizontal) and time (vertical)."""
    raise NotImplementedError
