"""A collection's episodes so far, and the Minari dataset made from them in one step.

``purl-gym collect`` keeps each recorded episode in a partial store inside the datasets
directory, ``.partial/<dataset id>/`` (hidden: ``minari.list_local_datasets()`` skips hidden
directories), as one file per episode written atomically (:func:`purl_gym.files.write_bytes`),
beside ``arguments.json``, the arguments that decide the episodes. A collection that was
stopped continues from there (``--resume``). Once every episode is there, the dataset is
written into a temporary datasets directory inside the store and renamed into place: a
kill never leaves a half dataset that Minari lists, and the dataset it replaces (with
``--overwrite``) stays until the new one is whole. The store is removed after the rename.

The episode files are pickles of Minari's ``EpisodeBuffer`` that this module wrote itself;
they are read back only from the store of the dataset being collected.
"""

from __future__ import annotations

import contextlib
import json
import os
import pickle
import shutil
from collections.abc import Callable
from pathlib import Path
from typing import Any

from purl_gym.files import sync_directory, sync_tree, write_bytes, write_text
from purl_gym_agents.experiments.journal import ARGUMENTS_FILE, check_same_arguments

__all__ = ["PARTIAL_DIR", "PartialDataset"]

PARTIAL_DIR = ".partial"
"""The directory of the partial stores, inside the datasets directory."""


class PartialDataset:
    """The partial store of dataset ``dataset_id`` in the datasets directory ``root``.

    Parameters
    ----------
    root
        The Minari datasets directory (``MINARI_DATASETS_PATH``).
    dataset_id
        The dataset's id, ``namespace/name-vN``.
    arguments
        The arguments that decide the episodes, by command-line option (JSON values).
    resume
        Continue the store there (its arguments must equal ``arguments``); a missing store
        starts a new one.
    overwrite
        Remove a store there and start again.

    Raises
    ------
    FileExistsError
        If a store exists and neither ``resume`` nor ``overwrite`` is given.
    ValueError
        On ``resume``, if the store's arguments differ.
    """

    def __init__(self, root: str | Path, dataset_id: str, arguments: dict[str, Any],
                 resume: bool, overwrite: bool) -> None:
        self.root = Path(root)
        self.dataset_id = dataset_id
        self.directory = self.root / PARTIAL_DIR / dataset_id
        stored = self.directory / ARGUMENTS_FILE
        if stored.is_file() and overwrite:
            shutil.rmtree(self.directory)
        if stored.is_file():
            if not resume:
                raise FileExistsError(
                    f"a stopped collection of {dataset_id} is in {self.directory} "
                    f"({len(self._files())} of {json.loads(stored.read_text())['--episodes']} "
                    "episodes); pass --resume to continue it, or --overwrite to start again")
            check_same_arguments(json.loads(stored.read_text()), arguments,
                                 f"--resume: the collection of {dataset_id} in {self.directory}")
        else:
            self.directory.mkdir(parents=True, exist_ok=True)
            write_text(stored, json.dumps(arguments, indent=2))

    def _files(self) -> list[Path]:
        return sorted(self.directory.glob("episode-*.pkl"))

    def episodes(self) -> dict[int, Any]:
        """The episodes recorded so far: index -> ``EpisodeBuffer``."""
        found = {}
        for path in self._files():
            with open(path, "rb") as f:
                found[int(path.stem.removeprefix("episode-"))] = pickle.load(f)
        return found

    def add(self, index: int, buffer: Any) -> None:
        """Keep episode ``index``'s ``EpisodeBuffer``."""
        write_bytes(self.directory / f"episode-{index:06d}.pkl", pickle.dumps(buffer))

    def create(self, write: Callable[[], Any]) -> None:
        """Make the dataset: ``write()`` (``minari.create_dataset_from_buffers``) writes it
        into a temporary datasets directory, which is renamed into place, replacing an
        earlier dataset of the same id; then the store is removed."""
        from minari.namespace import create_namespace, list_local_namespaces

        staging = self.directory / "datasets"
        shutil.rmtree(staging, ignore_errors=True)  # a kill during an earlier write
        root = os.environ.get("MINARI_DATASETS_PATH")
        os.environ["MINARI_DATASETS_PATH"] = str(staging)
        try:
            write()
        finally:
            _restore("MINARI_DATASETS_PATH", root)
        namespace = self.dataset_id.rpartition("/")[0]
        if namespace and namespace not in list_local_namespaces():
            create_namespace(namespace)
        target = self.root / self.dataset_id
        sync_tree(staging / self.dataset_id)
        if target.exists():
            target.rename(self.directory / "replaced")
        target.parent.mkdir(parents=True, exist_ok=True)
        (staging / self.dataset_id).rename(target)
        sync_directory(target.parent)
        shutil.rmtree(self.directory)
        for empty in self.directory.relative_to(self.root / PARTIAL_DIR).parents[:-1]:
            with contextlib.suppress(OSError):  # not empty: another dataset's store
                (self.root / PARTIAL_DIR / empty).rmdir()
        with contextlib.suppress(OSError):
            (self.root / PARTIAL_DIR).rmdir()


def _restore(name: str, value: str | None) -> None:
    """Set environment variable ``name`` back to ``value`` (``None``: unset)."""
    if value is None:
        os.environ.pop(name, None)
    else:
        os.environ[name] = value

