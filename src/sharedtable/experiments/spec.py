"""Experiment files: which conditions to run, how many seeds, and the paper's values."""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from pydantic import BaseModel, ConfigDict, Field, ValidationError

from sharedtable import datafiles
from sharedtable.errors import SharedTableError
from sharedtable.sim.config import SimConfig, make_config


class PaperValue(BaseModel):
    model_config = ConfigDict(extra="forbid")

    layout: str
    robot: str
    task_time_s: tuple[float, float]  # (mean, std) [s]
    safety_stops: tuple[float, float]  # (mean, std)


class ExperimentFile(BaseModel):
    """Schema of an experiment TOML file (see ``docs/experiments.md``)."""

    model_config = ConfigDict(extra="forbid")

    name: str
    description: str = ""
    runs: int = Field(10, ge=1, description="seeds per condition")
    first_seed: int = Field(0, ge=0)
    planner: str = "exact"
    layouts: list[str] = Field(min_length=1)
    robots: list[str] = Field(min_length=1)
    humans: list[str] = Field(["closest"], min_length=1)
    sim: dict[str, Any] = Field(default_factory=dict)
    paper: list[PaperValue] = Field(default_factory=list)


@dataclass(frozen=True)
class Condition:
    """One cell of the experiment: layout x robot x human x planner x parameters."""

    layout: str
    robot: str
    human: str
    planner: str
    config: SimConfig

    @property
    def config_hash(self) -> str:
        """Short stable hash of the simulator parameters (part of every run's key)."""
        blob = json.dumps(self.config.model_dump(), sort_keys=True).encode()
        return hashlib.sha1(blob).hexdigest()[:12]

    @property
    def label(self) -> str:
        return f"{self.layout}/{self.robot}"


@dataclass(frozen=True)
class Run:
    condition: Condition
    seed: int

    @property
    def key(self) -> tuple:
        c = self.condition
        return (c.layout, c.robot, c.human, c.planner, c.config_hash, self.seed)


class Experiment:
    """A validated experiment: its conditions, runs and reference values."""

    def __init__(self, spec: ExperimentFile, source: str) -> None:
        self.spec = spec
        self.source = source
        self.config = make_config(spec.sim, source=f"{source} [sim]")

    @property
    def name(self) -> str:
        return self.spec.name

    def with_overrides(
        self, runs: int | None = None, planner: str | None = None, sim: dict | None = None
    ) -> Experiment:
        data = self.spec.model_dump()
        if runs is not None:
            data["runs"] = runs
        if planner is not None:
            data["planner"] = planner
        if sim:
            data["sim"] = data["sim"] | sim
        return Experiment(ExperimentFile.model_validate(data), self.source)

    def conditions(self) -> list[Condition]:
        s = self.spec
        return [
            Condition(lay, rob, hum, s.planner, self.config)
            for lay in s.layouts
            for rob in s.robots
            for hum in s.humans
        ]

    def runs(self) -> list[Run]:
        s = self.spec
        return [
            Run(c, seed)
            for c in self.conditions()
            for seed in range(s.first_seed, s.first_seed + s.runs)
        ]

    def paper_values(self) -> dict[tuple[str, str], PaperValue]:
        return {(p.layout, p.robot): p for p in self.spec.paper}


def builtin_experiments() -> list[str]:
    """Names of the experiments shipped with the package."""
    return datafiles.builtin("experiment")


def load_experiment(name_or_path: str | Path) -> Experiment:
    """A built-in experiment by name (``paper``) or an experiment TOML file by path."""
    text, source = datafiles.read_text("experiment", name_or_path)
    try:
        spec = ExperimentFile.model_validate(datafiles.parse_toml(text, source))
    except ValidationError as exc:
        raise SharedTableError(f"{source}: {datafiles.first_error(exc, ExperimentFile)}") from None
    return Experiment(spec, source)
