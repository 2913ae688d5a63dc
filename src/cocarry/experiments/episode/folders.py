"""Where an episode's files go under an output folder: plain names only."""

from __future__ import annotations

from pathlib import Path


def episode_folder(scenario: str, human: str, seed: int) -> str:
    """Where an episode of the protocol goes under the output folder: plain names only,
    so a scenario given as a path (``../lab/run.yaml``) cannot lead outside it."""
    return f"episodes/{_safe_name(scenario)}/{_safe_name(human)}/seed{seed}"


def _safe_name(text: str) -> str:
    stem = Path(text).stem if text.endswith((".yaml", ".yml")) else Path(text).name
    return folder_name(stem)


def folder_name(text: str) -> str:
    """``text`` as one plain folder name: letters, digits, ``-``, ``_`` and ``.``, the
    rest (spaces, slashes) as ``_``; never empty, never ``..``."""
    cleaned = "".join(c if c.isalnum() or c in "-_." else "_" for c in text).strip(".")
    return cleaned or "scenario"
