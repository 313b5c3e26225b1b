"""K-fold cross-validation over the training objects only (the held-out split is never touched).

Each training object (ground truth or curated) goes to one fold, stratified like the held-out
split (by ground-truth category and by curated class). For each fold the model is trained with
that fold added to the held-out set, so the fold's objects, their ground truth and every pair
touching them are unseen; the out-of-fold predictions of all folds are pooled and scored with
the held-out metrics.
"""

import math
import random
import time
from dataclasses import asdict, replace

import numpy as np
import torch

from .data import Dataset
from .evaluate import curated_metrics, ground_truth_metrics
from .train import TrainConfig, train


def make_folds(dataset: Dataset, folds: int, seed: int = 0) -> list[set[str]]:
    """Training objects dealt to `folds` folds, stratified by category (GT) and class (curated)."""
    if folds < 2:
        raise ValueError("cross-validation needs at least 2 folds")
    train_objects = set(dataset.train_objects())
    groups: dict[str, list[str]] = {}
    for name in sorted(train_objects):
        if name in dataset.ground_truth:
            key = "gt:" + dataset.categories.get(name, "")
        else:
            key = f"curated:{dataset.curated_tiers.get(name, 0)}"
        groups.setdefault(key, []).append(name)
    rng = random.Random(seed)
    out: list[set[str]] = [set() for _ in range(folds)]
    position = 0  # continues across groups so that the folds stay the same size
    for key in sorted(groups):
        names = groups[key]
        rng.shuffle(names)
        for name in names:
            out[position % folds].add(name)
            position += 1
    return out


def cross_validate(
    dataset: Dataset,
    embed,
    config: TrainConfig,
    folds: int = 5,
    fold_seed: int = 0,
    log=None,
) -> dict:
    """Pooled out-of-fold metrics on the training objects: ground truth and curated classes."""
    start = time.perf_counter()
    log10_pred: dict[str, float] = {}
    for i, fold in enumerate(make_folds(dataset, folds, fold_seed)):
        sub = replace(dataset, heldout=dataset.heldout | fold)
        result = train(sub, embed, config)
        names = sorted(fold)
        z = torch.from_numpy(np.ascontiguousarray(embed(names)))
        with torch.inference_mode():
            logs = result.model(z).numpy().astype(np.float64) / math.log(10)
        log10_pred.update(zip(names, logs.tolist(), strict=True))
        if log is not None:
            log(f"fold {i + 1}/{folds}: {len(names)} objects, trained in {result.seconds:.1f} s")
    train_gt = dataset.train_ground_truth()
    gt = {n: k for n, k in train_gt.items() if n in log10_pred}
    curated = {n: t for n, t in dataset.train_curated().items() if n in log10_pred}
    return {
        "folds": folds,
        "fold_seed": fold_seed,
        "train_config": asdict(config),
        "ground_truth": ground_truth_metrics(log10_pred, gt, config.threshold_gpa),
        "curated": curated_metrics(log10_pred, curated, config.threshold_gpa),
        "seconds": time.perf_counter() - start,
    }


def format_cv_report(result: dict, encoder_id: str) -> str:
    gt, cur = result["ground_truth"], result["curated"]
    c = result["train_config"]
    label = (
        f"seed {c['seed']}, {c['epochs']} epochs, lambda rank/reg/mode "
        f"{c['lambda_rank']:g}/{c['lambda_reg']:g}/{c['lambda_mode']:g}"
    )
    lines = [
        f"StiffNET {result['folds']}-fold cross-validation on the training objects "
        f"(encoder {encoder_id}; fold seed {result['fold_seed']}; held-out split unused; "
        f"{result['seconds']:.0f} s)",
        "",
        "| config | GT objects | Spearman (log k) | pair acc. | deformable/rigid acc. "
        "| median abs log10 err | curated objects | curated pair acc. | curated mode acc. |",
        "|---|---|---|---|---|---|---|---|---|",
        f"| {label} | {gt['objects']} | {gt['spearman']:.3f} | {gt['pair_accuracy']:.3f} | "
        f"{gt['mode_accuracy']:.3f} | {gt['median_abs_log10_error']:.3f} | "
        f"{cur['objects']} | {cur.get('pair_accuracy', float('nan')):.3f} | "
        f"{cur.get('mode_accuracy', float('nan')):.3f} |",
    ]
    return "\n".join(lines)
