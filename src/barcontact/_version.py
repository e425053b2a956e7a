"""The installed package version, in a module of its own so that nothing inside the
package needs to import the package root for it."""

from __future__ import annotations

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("barcontact")
except PackageNotFoundError:  # running from a source tree
    __version__ = "0+unknown"
