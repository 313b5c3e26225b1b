"""Shipped data: ground-truth moduli, curated hardness classes, pairs, held-out split.

Files (data/stiffnet/):
  ground_truth.csv     name, youngs_modulus_gpa, category, source
  curated_objects.csv  name, tier (1..8), category, note   (objects without ground truth)
  pairs.csv            object_a, object_b, harder (+1: a harder), confidence, source
  heldout.csv          name, kind (ground_truth|curated)   (never seen in training)
pairs.csv and heldout.csv are written by `stiffnet derive-pairs` from the first two.
"""

import csv
import hashlib
import io
import math
import random
from dataclasses import dataclass
from itertools import combinations
from pathlib import Path

from ..fileio import atomic_output
from .errors import DataError
from .text import normalize

GT_FILE = "ground_truth.csv"
CURATED_FILE = "curated_objects.csv"
PAIRS_FILE = "pairs.csv"
HELDOUT_FILE = "heldout.csv"
PAIR_FIELDS = ["object_a", "object_b", "harder", "confidence", "source"]
SOURCE_GT = "derived_from_ground_truth"
SOURCE_CURATED = "curated_by_visgrasp_authors"
NUM_TIERS = 8
DEFORMABLE_MAX_TIER = 4  # tiers 1..4 lie below 0.1 GPa


def tier_of_modulus(k_gpa: float) -> int:
    """Hardness class: 1 below 1e-4 GPa, one class per decade, 8 at and above 100 GPa."""
    return int(min(NUM_TIERS, max(1, math.floor(math.log10(k_gpa)) + 6)))


def tier_is_rigid(tier: int, threshold_gpa: float) -> bool | None:
    """Side of the threshold of every modulus in class `tier`: True rigid, False deformable,
    None when the class straddles the threshold."""
    log_thr = math.log10(threshold_gpa)
    low = -math.inf if tier <= 1 else tier - 6
    high = math.inf if tier >= NUM_TIERS else tier - 5
    if low >= log_thr:
        return True
    if high <= log_thr:
        return False
    return None


@dataclass(frozen=True)
class Pair:
    a: str
    b: str
    harder: int  # +1 when a is harder than b, -1 otherwise
    confidence: float
    source: str


@dataclass
class Dataset:
    ground_truth: dict[str, float]  # name -> GPa
    categories: dict[str, str]
    curated_tiers: dict[str, int]
    pairs: list[Pair]
    heldout: set[str]

    def train_pairs(self) -> list[Pair]:
        return [p for p in self.pairs if p.a not in self.heldout and p.b not in self.heldout]

    def train_ground_truth(self) -> dict[str, float]:
        return {n: k for n, k in self.ground_truth.items() if n not in self.heldout}

    def heldout_ground_truth(self) -> dict[str, float]:
        return {n: k for n, k in self.ground_truth.items() if n in self.heldout}

    def train_curated(self) -> dict[str, int]:
        return {n: t for n, t in self.curated_tiers.items() if n not in self.heldout}

    def heldout_curated(self) -> dict[str, int]:
        return {n: t for n, t in self.curated_tiers.items() if n in self.heldout}

    def train_objects(self) -> list[str]:
        names = set(self.train_ground_truth())
        for p in self.train_pairs():
            names.update((p.a, p.b))
        return sorted(names)


def _read_csv(path: Path, required: list[str]) -> list[dict[str, str]]:
    if not path.is_file():
        raise DataError(f"missing data file {path}")
    with open(path, newline="", encoding="utf-8") as handle:
        reader = csv.DictReader(handle)
        missing = [c for c in required if c not in (reader.fieldnames or [])]
        if missing:
            raise DataError(f"{path}: missing columns {missing}")
        return list(reader)


def _positive_float(value: str, where: str) -> float:
    try:
        number = float(value)
    except ValueError as exc:
        raise DataError(f"{where}: not a number: {value!r}") from exc
    if not math.isfinite(number) or number <= 0:
        raise DataError(f"{where}: must be a positive finite number, got {value!r}")
    return number


def load_ground_truth(path: Path) -> tuple[dict[str, float], dict[str, str]]:
    moduli: dict[str, float] = {}
    categories: dict[str, str] = {}
    for line, row in enumerate(_read_csv(path, ["name", "youngs_modulus_gpa", "source"]), start=2):
        name = normalize(row["name"])
        if name in moduli:
            raise DataError(f"{path}:{line}: duplicate object {name!r}")
        if not row["source"].strip():
            raise DataError(f"{path}:{line}: empty source note")
        moduli[name] = _positive_float(row["youngs_modulus_gpa"], f"{path}:{line}")
        categories[name] = row.get("category", "").strip()
    return moduli, categories


def load_curated(path: Path) -> tuple[dict[str, int], dict[str, str]]:
    tiers: dict[str, int] = {}
    categories: dict[str, str] = {}
    for line, row in enumerate(_read_csv(path, ["name", "tier"]), start=2):
        name = normalize(row["name"])
        if name in tiers:
            raise DataError(f"{path}:{line}: duplicate object {name!r}")
        try:
            tier = int(row["tier"])
        except ValueError as exc:
            raise DataError(f"{path}:{line}: tier must be an integer") from exc
        if not 1 <= tier <= NUM_TIERS:
            raise DataError(f"{path}:{line}: tier must be in 1..{NUM_TIERS}")
        tiers[name] = tier
        categories[name] = row.get("category", "").strip()
    return tiers, categories


def load_pairs(path: Path) -> list[Pair]:
    pairs = []
    for line, row in enumerate(_read_csv(path, PAIR_FIELDS), start=2):
        where = f"{path}:{line}"
        harder = row["harder"].strip()
        if harder not in ("1", "+1", "-1"):
            raise DataError(f"{where}: harder must be +1 or -1, got {harder!r}")
        confidence = float(row["confidence"])
        if not 0.0 <= confidence <= 1.0:
            raise DataError(f"{where}: confidence must be in [0, 1]")
        a, b = normalize(row["object_a"]), normalize(row["object_b"])
        if a == b:
            raise DataError(f"{where}: an object compared with itself")
        pairs.append(Pair(a, b, 1 if harder != "-1" else -1, confidence, row["source"].strip()))
    return pairs


def load_heldout(path: Path) -> set[str]:
    return {normalize(row["name"]) for row in _read_csv(path, ["name"])}


def load_dataset(folder: Path) -> Dataset:
    ground_truth, categories = load_ground_truth(folder / GT_FILE)
    curated, curated_categories = load_curated(folder / CURATED_FILE)
    overlap = set(ground_truth) & set(curated)
    if overlap:
        raise DataError(f"objects both with ground truth and curated: {sorted(overlap)[:5]}")
    categories.update(curated_categories)
    return Dataset(
        ground_truth,
        categories,
        curated,
        load_pairs(folder / PAIRS_FILE),
        load_heldout(folder / HELDOUT_FILE),
    )


def data_hash(folder: Path) -> str:
    """sha256 over the files training reads (line endings normalised)."""
    digest = hashlib.sha256()
    for name in (GT_FILE, CURATED_FILE, PAIRS_FILE, HELDOUT_FILE):
        digest.update(name.encode())
        digest.update((folder / name).read_bytes().replace(b"\r\n", b"\n"))
    return digest.hexdigest()


def write_atomic(path: Path, text: str) -> None:
    with atomic_output(path, "w", encoding="utf-8", newline="") as handle:
        handle.write(text)


def pairs_to_csv(pairs: list[Pair]) -> str:
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(PAIR_FIELDS)
    for p in pairs:
        writer.writerow([p.a, p.b, f"{p.harder:+d}", f"{p.confidence:.3f}", p.source])
    return buffer.getvalue()


def split_heldout(
    ground_truth_categories: dict[str, str],
    curated_tiers: dict[str, int],
    fraction: float,
    seed: int,
) -> list[tuple[str, str]]:
    """Random held-out objects, stratified by category (ground truth) and by tier (curated)."""
    rng = random.Random(seed)
    heldout: list[tuple[str, str]] = []
    for kind, groups in (
        ("ground_truth", _group(ground_truth_categories)),
        ("curated", _group({n: str(t) for n, t in curated_tiers.items()})),
    ):
        for key in sorted(groups):
            names = sorted(groups[key])
            rng.shuffle(names)
            count = int(round(fraction * len(names)))
            heldout += [(n, kind) for n in sorted(names[:count])]
    return heldout


def _group(labels: dict[str, str]) -> dict[str, list[str]]:
    groups: dict[str, list[str]] = {}
    for name, label in labels.items():
        groups.setdefault(label, []).append(name)
    return groups


def derive_pairs(
    ground_truth: dict[str, float],
    curated_tiers: dict[str, int],
    seed: int,
    max_gt_pairs: int,
    max_curated_pairs: int,
    max_cross_pairs: int,
) -> list[Pair]:
    """Pairs from ground-truth moduli and from the authors' hardness classes (no LLM involved).

    ground truth vs ground truth: ordered by modulus; confidence grows with the log10 gap
      (0.5 at a 0.25-decade gap, 1.0 at 1 decade and beyond); gaps under 0.1 decade skipped.
    curated vs curated / ground truth: ordered by class; confidence 0.5 one class apart,
      0.8 two apart, 0.95 three or more; same-class pairs skipped.
    """
    rng = random.Random(seed)

    def pick(candidates: list[Pair], limit: int) -> list[Pair]:
        rng.shuffle(candidates)
        return candidates[:limit]

    def oriented(a: str, b: str, a_harder: bool, confidence: float, source: str) -> Pair:
        if rng.random() < 0.5:  # random orientation so harder is balanced
            return Pair(a, b, 1 if a_harder else -1, confidence, source)
        return Pair(b, a, -1 if a_harder else 1, confidence, source)

    gt_names = sorted(ground_truth)
    gt_pairs = []
    for a, b in combinations(gt_names, 2):
        gap = abs(math.log10(ground_truth[a]) - math.log10(ground_truth[b]))
        if gap < 0.1:
            continue
        confidence = min(1.0, 0.5 + 0.5 * max(0.0, gap - 0.25) / 0.75)
        gt_pairs.append(
            oriented(a, b, ground_truth[a] > ground_truth[b], round(confidence, 3), SOURCE_GT)
        )

    def class_confidence(gap: int) -> float:
        return {1: 0.5, 2: 0.8}.get(gap, 0.95)

    curated_names = sorted(curated_tiers)
    curated_pairs = []
    for a, b in combinations(curated_names, 2):
        gap = abs(curated_tiers[a] - curated_tiers[b])
        if gap:
            curated_pairs.append(
                oriented(
                    a, b, curated_tiers[a] > curated_tiers[b], class_confidence(gap), SOURCE_CURATED
                )
            )
    cross_pairs = []
    for a in curated_names:
        for b in gt_names:
            gap = abs(curated_tiers[a] - tier_of_modulus(ground_truth[b]))
            if gap:
                cross_pairs.append(
                    oriented(
                        a,
                        b,
                        curated_tiers[a] > tier_of_modulus(ground_truth[b]),
                        class_confidence(gap),
                        SOURCE_CURATED,
                    )
                )
    return (
        pick(gt_pairs, max_gt_pairs)
        + pick(curated_pairs, max_curated_pairs)
        + pick(cross_pairs, max_cross_pairs)
    )
