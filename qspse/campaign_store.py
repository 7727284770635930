"""A campaign's results on disk, streamed as its batches finish, so that a rerun resumes.

Layout of an output folder:

- `campaign.json`: the specification (`Campaign.to_json`, seed included), the batch size and the
  number of batches and runs; written once, before any flight. A rerun with another
  specification in the same folder is refused.
- `batches/batch-NNNNN.csv`: the rows of plan batch NNNNN (`qspse.campaign.plan`), written to a
  temporary name and renamed when whole, so a file there is always a finished batch.
- `metrics.csv`: every run's row, ordered by run; written only when every batch is there (its
  presence means the campaign is complete). The cells are the batch files' text, unchanged, so
  the table of a resumed campaign is byte-equal to an uninterrupted one's.
"""

from __future__ import annotations

import csv
import hashlib
import json
import os
from pathlib import Path

from qspse.campaign import Campaign

SPEC_FILE = "campaign.json"
BATCH_DIR = "batches"
METRICS_FILE = "metrics.csv"
FORMAT = 1  #: layout version written in campaign.json


def specification(c: Campaign, batch_size: int, batches: int) -> dict:
    """What campaign.json holds: the campaign (seed included) and how it is cut into batches."""
    return {
        "format": FORMAT,
        "campaign": c.to_json(),
        "seed": c.seed,
        "runs": c.runs,
        "batch_size": batch_size,
        "batches": batches,
    }


def digest(spec: dict) -> str:
    """A short hash of a specification (names the campaign's tasks on a cluster)."""
    return hashlib.sha256(json.dumps(spec, sort_keys=True).encode()).hexdigest()[:16]


def _atomic_write(path: Path, text: str) -> None:
    """Write text to a temporary file beside path, then rename it to path (a reader sees all or nothing)."""
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    with tmp.open("w", newline="") as f:
        f.write(text)
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)


def _csv_text(rows: list[dict]) -> str:
    """Rows as CSV text with a header (None: empty cell; floats by repr, exact)."""
    import io

    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=list(rows[0]), lineterminator="\r\n")
    w.writeheader()
    w.writerows({k: ("" if v is None else v) for k, v in r.items()} for r in rows)
    return buf.getvalue()


def parse_cell(key: str, text: str) -> object:
    """A table cell back to its value: '' None, 'controller' a name, 'run' an int, else a float."""
    if text == "":
        return None
    if key == "controller":
        return text
    if key == "run":
        return int(text)
    return float(text)


class CampaignStore:
    """An output folder holding one campaign's specification and its finished batches."""

    def __init__(self, out: Path | str) -> None:
        self.out = Path(out)
        self.batch_dir = self.out / BATCH_DIR

    def stored_spec(self) -> dict | None:
        """The specification saved in the folder, or None when there is none."""
        path = self.out / SPEC_FILE
        return json.loads(path.read_text()) if path.exists() else None

    def check(self, spec: dict) -> None:
        """ValueError naming what differs when the folder holds another campaign than spec (reads only)."""
        stored = self.stored_spec() if self.out.is_dir() else None
        if stored is None and (self.out / METRICS_FILE).exists():
            raise ValueError(
                f"{self.out} holds a {METRICS_FILE} of a campaign without {SPEC_FILE} (an earlier "
                "version's); use another --out"
            )
        want = json.loads(json.dumps(spec))
        if stored is None or stored == want:
            return
        changed = [k for k in sorted(set(stored) | set(want)) if stored.get(k) != want.get(k) and k != "campaign"]
        a, b = stored.get("campaign", {}), want["campaign"]
        changed = list(dict.fromkeys([k for k in sorted(set(a) | set(b)) if a.get(k) != b.get(k)] + changed))
        raise ValueError(
            f"{self.out} holds another campaign (its {', '.join(changed)} differ); "
            "use another --out, or the same options to resume it"
        )

    def open(self, spec: dict) -> None:
        """Create the folder for spec and save spec, or check that the folder holds spec (ValueError if not)."""
        self.check(spec)
        self.batch_dir.mkdir(parents=True, exist_ok=True)
        if self.stored_spec() is None:
            _atomic_write(self.out / SPEC_FILE, json.dumps(spec, indent=1, sort_keys=True) + "\n")

    def batch_path(self, index: int) -> Path:
        """The file of plan batch `index`."""
        return self.batch_dir / f"batch-{index:05d}.csv"

    def done(self) -> set[int]:
        """The plan indices of the finished batches."""
        if not self.batch_dir.is_dir():
            return set()
        return {int(p.stem.split("-")[1]) for p in self.batch_dir.glob("batch-*.csv")}

    def write_batch(self, index: int, rows: list[dict]) -> None:
        """Keep a finished batch's rows (all or nothing)."""
        _atomic_write(self.batch_path(index), _csv_text(rows))

    def _tables(self) -> tuple[list[str], list[dict[str, str]]]:
        """The finished batches' header (union, in first-seen order) and their rows as text, ordered by run."""
        fields: dict[str, None] = {}
        rows: list[dict[str, str]] = []
        for index in sorted(self.done()):
            with self.batch_path(index).open(newline="") as f:
                reader = csv.DictReader(f)
                fields.update(dict.fromkeys(reader.fieldnames or ()))
                rows += list(reader)
        rows.sort(key=lambda r: int(r["run"]))
        return list(fields), rows

    def rows(self) -> list[dict]:
        """Every finished run's row with typed values (None: not applicable), ordered by run."""
        _, rows = self._tables()
        return [{k: parse_cell(k, v or "") for k, v in r.items()} for r in rows]

    def write_table(self, path: Path) -> Path:
        """Write the finished runs' rows, ordered by run, to path (the batch files' cells unchanged)."""
        fields, rows = self._tables()
        import io

        buf = io.StringIO()
        w = csv.DictWriter(buf, fieldnames=fields, restval="", lineterminator="\r\n")
        w.writeheader()
        w.writerows(rows)
        _atomic_write(path, buf.getvalue())
        return path

    def complete(self) -> bool:
        """True when every batch of the stored specification is finished."""
        spec = self.stored_spec()
        return spec is not None and len(self.done()) == spec["batches"]
