"""The native module of the binc package (Rust, PyO3). Use the functions of
`binc` itself; these are their building blocks."""

from typing import List, Optional, Sequence, Tuple

class ConfigError(ValueError):
    """A configuration binc refuses, with the command line's one-line
    message. `key` names the dotted key at fault (None when a file or the
    dict as a whole is)."""

    key: Optional[str]

def scenario_json(name: str) -> str:
    """The full configuration of built-in scenario `name` as JSON."""

def resolve_json(config_json: Optional[str], set: Sequence[str]) -> str:
    """The resolved configuration of a dict (JSON) and KEY=VALUE overrides,
    as JSON; raises ConfigError."""

def run(config_json: Optional[str], set: Sequence[str], out: str) -> None:
    """Runs one configuration into the new directory `out` (the GIL is
    released meanwhile); raises ConfigError before anything runs."""

def run_many(items: Sequence[Tuple[Optional[str], List[str], str]], jobs: int) -> None:
    """Runs (config JSON, overrides, out directory) items, `jobs` at a
    time, without the GIL; every configuration is checked first."""

def version() -> str:
    """The binc version."""
