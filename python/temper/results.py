"""An experiment's results as pandas DataFrames, read from its output folder."""

import json
import os

import pandas as pd


class Results:
    """The output folder of one ``temper run``: its journal and summaries."""

    def __init__(self, path):
        self.path = os.fspath(path)
        journal = os.path.join(self.path, "journal.jsonl")
        if not os.path.isfile(journal):
            raise FileNotFoundError(
                f"{self.path} is not the output of `temper run`: it has no journal.jsonl"
            )
        self._journal = journal

    def events(self, kind=None):
        """Every journaled event (or those of ``kind``, e.g. ``"trial"``), in journal order.

        A line torn by a crash (the last, without its newline) is left out, as ``--resume``
        cuts it.
        """
        out = []
        with open(self._journal, encoding="utf-8") as f:
            for n, line in enumerate(f, 1):
                if not line.endswith("\n"):
                    break
                try:
                    event = json.loads(line)
                except json.JSONDecodeError as e:
                    raise ValueError(f"{self._journal}:{n}: not a journal event: {e}") from e
                if kind is None or event.get("event") == kind:
                    out.append(event)
        return out

    def trials(self):
        """Every S0 trial, one row each, in journal order."""
        return self._frame("trial")

    def episodes(self):
        """Every S1 episode, one row each, in journal order."""
        return self._frame("episode")

    def summary(self):
        """The S0 summary (``summary.csv``) or, for an S1 experiment, ``coin_summary.csv``;
        both concatenated under a ``problem`` column when the experiment ran both."""
        frames = []
        for name, problem in (("summary.csv", "graspability"), ("coin_summary.csv", "coin")):
            p = os.path.join(self.path, name)
            if os.path.isfile(p):
                frames.append(pd.read_csv(p).assign(problem=problem))
        if not frames:
            raise FileNotFoundError(
                f"{self.path} has no summary yet (summary.csv, coin_summary.csv): the "
                "experiment has not finished"
            )
        return frames[0] if len(frames) == 1 else pd.concat(frames, ignore_index=True)

    def _frame(self, kind):
        rows = [{k: v for k, v in e.items() if k != "event"} for e in self.events(kind)]
        return pd.DataFrame(rows)

    def __repr__(self):
        return f"temper.Results({self.path!r})"


def read(path):
    """The results of ``temper run`` in the folder ``path``."""
    return Results(path)
