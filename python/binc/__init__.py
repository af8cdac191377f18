"""binc from Python: run UAV-swarm scenarios in-process and analyse them with pandas.

>>> import binc
>>> cfg = binc.scenario("straight")          # the full default configuration, as a dict
>>> r = binc.run(cfg, swarm__n=100, sim__duration_s=30, network__protocol="binc")
>>> r.summary["overhead_kbps_per_node"]["total"]
>>> r.timeseries.plot(x="time_s", y="route_reachability")
>>> df = binc.sweep([dict(cfg, seed=s) for s in range(1, 5)], jobs=2)

Configurations are resolved and checked exactly as ``binc run`` does them:
a dict plays the part of a scenario file, and each override the part of a
``--set KEY=VALUE`` (keyword arguments use ``__`` for the dots:
``swarm__n=100`` is ``--set swarm.n=100``). A configuration binc refuses
raises :class:`ConfigError`, whose ``key`` names the key at fault.
Runs release the GIL, so threads of your own keep going meanwhile.
"""

from __future__ import annotations

import json
import os
import shutil
import tempfile
from typing import Any, Iterable, Mapping, Optional, Sequence, Union

import pandas as pd

from . import _binc
from ._binc import ConfigError

__all__ = ["ConfigError", "Result", "resolve", "run", "scenario", "sweep", "__version__"]
__version__: str = _binc.version()

#: The files of a run directory that :class:`Result` reads as DataFrames.
_TABLES = {
    "timeseries": "timeseries.csv",
    "trajectories": "trajectories.csv",
    "cluster_events": "cluster_events.csv",
    "links": "links.csv",
    "faults": "faults.csv",
}


def scenario(name: str = "straight") -> dict:
    """The full configuration of a built-in scenario (``straight`` or
    ``obstacle``) as a nested dict: every section and key, at its default
    (docs/config.md lists them)."""
    return json.loads(_binc.scenario_json(name))


def _value(v: Any) -> str:
    """An override's value as the TOML literal of ``--set`` (JSON's
    literals are TOML's for numbers, booleans, strings and arrays)."""
    if isinstance(v, str):
        return json.dumps(v)
    if v is None:
        raise ConfigError("an override cannot be None: leave the key out for its default")
    return json.dumps(v)


def _sets(overrides: Mapping[str, Any]) -> list:
    return [f"{k.replace('__', '.')}={_value(v)}" for k, v in overrides.items()]


def _config_json(config: Optional[Mapping[str, Any]]) -> Optional[str]:
    if config is None:
        return None
    if not isinstance(config, Mapping):
        raise ConfigError(f"the configuration must be a dict, not {type(config).__name__}")
    return json.dumps(config)


def resolve(config: Optional[Mapping[str, Any]] = None, **overrides: Any) -> dict:
    """The configuration a run of ``config`` with ``overrides`` would use,
    fully resolved and checked (raises :class:`ConfigError` as ``run``
    would), without running it."""
    return json.loads(_binc.resolve_json(_config_json(config), _sets(overrides)))


class Result:
    """A finished run: its directory (the outputs of ``binc run``), read
    lazily.

    Attributes:
        summary: summary.json as a dict (docs/outputs.md).
        config: the resolved configuration (config.toml) as a dict.
        timeseries: timeseries.csv, one row per sample interval.
        trajectories: trajectories.csv, one row per UAV and snapshot.
        cluster_events: cluster_events.csv, one row per role or head change.
        links: links.csv (empty without ``output.links_interval_s``).
        faults: faults.csv (empty without ``[[faults]]``).
    """

    def __init__(self, directory: str, owner: Optional[tempfile.TemporaryDirectory] = None):
        self.directory = directory
        self._owner = owner
        self._cache: dict = {}

    def _path(self, name: str) -> str:
        return os.path.join(self.directory, name)

    @property
    def summary(self) -> dict:
        with open(self._path("summary.json"), encoding="utf-8") as f:
            return json.load(f)

    @property
    def config(self) -> dict:
        return _toml_dict(self._path("config.toml"))

    def _table(self, attr: str) -> pd.DataFrame:
        if attr not in self._cache:
            path = self._path(_TABLES[attr])
            self._cache[attr] = pd.read_csv(path) if os.path.exists(path) else pd.DataFrame()
        return self._cache[attr]

    @property
    def timeseries(self) -> pd.DataFrame:
        return self._table("timeseries")

    @property
    def trajectories(self) -> pd.DataFrame:
        return self._table("trajectories")

    @property
    def cluster_events(self) -> pd.DataFrame:
        return self._table("cluster_events")

    @property
    def links(self) -> pd.DataFrame:
        return self._table("links")

    @property
    def faults(self) -> pd.DataFrame:
        return self._table("faults")

    def save(self, directory: Union[str, os.PathLike]) -> str:
        """Copies the run directory to ``directory`` (which must not exist),
        the same files ``binc run --out`` writes; returns its path."""
        directory = os.fspath(directory)
        if os.path.exists(directory):
            raise FileExistsError(f"{directory}: exists; choose a new directory")
        shutil.copytree(self.directory, directory)
        return directory

    def __repr__(self) -> str:
        s = self.summary
        return f"<binc.Result {s['scenario']} {s['protocol']}/{s['control']} N={s['n']} seed={s['seed']}>"


def _toml_dict(path: str) -> dict:
    try:
        import tomllib  # Python 3.11
    except ModuleNotFoundError:  # pragma: no cover
        import tomli as tomllib  # type: ignore
    with open(path, "rb") as f:
        return tomllib.load(f)


def run(config: Optional[Mapping[str, Any]] = None, **overrides: Any) -> Result:
    """Runs ``config`` (a dict like :func:`scenario`'s; None: the built-in
    straight scenario) with ``overrides`` in this process and returns its
    :class:`Result`. Same configuration and seed, same bytes as
    ``binc run``. The outputs live in a temporary directory until the
    result is garbage-collected; ``Result.save`` keeps them."""
    sets = _sets(overrides)
    cfg = _config_json(config)
    owner = tempfile.TemporaryDirectory(prefix="binc-")
    out = os.path.join(owner.name, "run")
    _binc.run(cfg, sets, out)
    return Result(out, owner)


def sweep(
    configs: Iterable[Mapping[str, Any]],
    jobs: Optional[int] = None,
    timeseries: bool = False,
) -> pd.DataFrame:
    """Runs every configuration (dicts like :func:`scenario`'s), ``jobs`` at
    a time (default: every core), and returns one tidy DataFrame: a row per
    run (``run`` is its index in ``configs``) with its seed, N, protocol
    and control and every summary.json value, flattened with dots
    (``overhead_kbps_per_node.total``). With ``timeseries=True``, a row per
    run and sample instead: the run's index, seed, N, protocol and control,
    then its timeseries.csv columns. Every configuration is checked before
    any runs."""
    configs = list(configs)
    jobs = jobs or os.cpu_count() or 1
    with tempfile.TemporaryDirectory(prefix="binc-sweep-") as tmp:
        items = [(_config_json(c), [], os.path.join(tmp, f"run{k}")) for k, c in enumerate(configs)]
        _binc.run_many(items, int(jobs))
        frames = []
        for k, (_, _, out) in enumerate(items):
            r = Result(out)
            s = r.summary
            head = {"run": k, "seed": s["seed"], "n": s["n"], "protocol": s["protocol"], "control": s["control"]}
            if timeseries:
                ts = r.timeseries.copy()
                for col, v in reversed(list(head.items())):
                    ts.insert(0, col, v)
                frames.append(ts)
            else:
                flat = pd.json_normalize(s, sep=".").iloc[0].to_dict()
                frames.append(pd.DataFrame([{**head, **{k2: v for k2, v in flat.items() if k2 not in head}}]))
        return pd.concat(frames, ignore_index=True) if frames else pd.DataFrame()
