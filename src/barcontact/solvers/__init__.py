"""barcontact.solvers."""
