"""Deterministic training of StiffNET on cached embeddings, and checkpoint I/O."""

import json
import math
import sys
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np
import torch

from ..fileio import atomic_output
from .data import Dataset, tier_is_rigid
from .errors import CheckpointFormatError, CheckpointMismatchError, CheckpointNotFoundError
from .model import MarginNet, StiffNet, mode_loss, rank_loss, reg_loss, total_loss
from .paths import train_command

CHECKPOINT_FORMAT = "visgrasp-stiffnet/1"


@dataclass
class TrainConfig:
    # epochs and lambda_mode chosen by `stiffnet cv` on the training objects (README)
    seed: int = 0
    epochs: int = 40
    batch_pairs: int = 256
    lr: float = 2e-3
    weight_decay: float = 1e-4
    hidden: tuple[int, ...] = (256, 128)
    dropout: float = 0.1
    margin_floor: float = 0.1
    lambda_rank: float = 1.0
    lambda_reg: float = 1.0
    huber_delta: float = 1.0
    clean_reg: bool = False  # regression term on noise-free embeddings
    balance_classes: bool = False  # weight L_reg so deformable and rigid objects count equally
    threshold_gpa: float = 0.1
    # weight of the logistic deformable/rigid term on training objects whose side of
    # threshold_gpa is known (ground truth, and curated classes that do not straddle it)
    lambda_mode: float = 3.0
    mode_temperature: float = 1.0  # in natural-log units of the modulus
    input_noise: float = 0.03  # std of Gaussian noise added to z (then re-normalised) in training
    extra: dict = field(default_factory=dict)


@dataclass
class TrainResult:
    model: StiffNet
    history: list[dict]
    seconds: float


def _tensor(x, dtype=torch.float32) -> torch.Tensor:
    return torch.as_tensor(np.asarray(x), dtype=dtype)


def train(dataset: Dataset, embed, config: TrainConfig, progress: bool = False) -> TrainResult:
    """embed(list[str]) -> (n, d) float32 L2-normalised embeddings (cached encoder)."""
    start = time.perf_counter()
    torch.manual_seed(config.seed)
    np.random.seed(config.seed)
    generator = torch.Generator().manual_seed(config.seed)
    previous_threads = torch.get_num_threads()
    torch.set_num_threads(1)  # bitwise-reproducible CPU reductions
    try:
        names = dataset.train_objects()
        index = {n: i for i, n in enumerate(names)}
        z = _tensor(embed(names))
        gt = dataset.train_ground_truth()
        gt_idx = torch.tensor([index[n] for n in sorted(gt)], dtype=torch.long)
        gt_k = _tensor([gt[n] for n in sorted(gt)])
        reg_weight = None
        if config.balance_classes:
            soft = gt_k < config.threshold_gpa
            n_soft, n_rigid = int(soft.sum()), int((~soft).sum())
            if n_soft and n_rigid:
                reg_weight = torch.where(soft, 0.5 / n_soft, 0.5 / n_rigid) * len(gt_k)
        mode_names, mode_rigid = [], []
        if config.lambda_mode:
            sides = {n: k >= config.threshold_gpa for n, k in gt.items()}
            for name, tier in dataset.train_curated().items():
                side = tier_is_rigid(tier, config.threshold_gpa)
                if name in index and side is not None:
                    sides[name] = side
            mode_names = sorted(sides)
            mode_rigid = [float(sides[n]) for n in mode_names]
        mode_idx = torch.tensor([index[n] for n in mode_names], dtype=torch.long)
        mode_y = _tensor(mode_rigid)
        log_threshold = math.log(config.threshold_gpa)
        pairs = dataset.train_pairs()
        pa = torch.tensor([index[p.a] for p in pairs], dtype=torch.long)
        pb = torch.tensor([index[p.b] for p in pairs], dtype=torch.long)
        py = _tensor([p.harder for p in pairs])
        beta = _tensor([p.confidence for p in pairs])
        both_gt = [p.a in gt and p.b in gt for p in pairs]
        dstar = _tensor(
            [
                abs(math.log(gt[p.a]) - math.log(gt[p.b])) if g else 0.0
                for p, g in zip(pairs, both_gt, strict=True)
            ]
        )

        init_bias = float(torch.log(gt_k).mean()) if len(gt_k) else 0.0
        model = StiffNet(z.shape[1], config.hidden, config.dropout, init_bias)
        margin_net = MarginNet(z.shape[1], floor=config.margin_floor)
        optimizer = torch.optim.AdamW(
            list(model.parameters()) + list(margin_net.parameters()),
            lr=config.lr,
            weight_decay=config.weight_decay,
        )
        steps_per_epoch = max(1, math.ceil(len(pairs) / config.batch_pairs))
        scheduler = torch.optim.lr_scheduler.CosineAnnealingLR(
            optimizer, T_max=config.epochs * steps_per_epoch
        )
        history = []
        epochs = range(config.epochs)
        bar = None
        if progress:
            from tqdm import tqdm

            bar = tqdm(epochs, desc="stiffnet train", unit="epoch", file=sys.stderr)
            epochs = bar
        for epoch in epochs:
            model.train()
            order = torch.randperm(len(pairs), generator=generator)
            sums = {"rank": 0.0, "reg": 0.0}
            for step in range(steps_per_epoch):
                batch = order[step * config.batch_pairs : (step + 1) * config.batch_pairs]
                z_in = z
                if config.input_noise > 0:
                    noise = torch.randn(z.shape, generator=generator) * config.input_noise
                    z_in = torch.nn.functional.normalize(z + noise, dim=-1)
                l_all = model(z_in)
                margin = margin_net(z_in[pa[batch]], z_in[pb[batch]], dstar[batch])
                l_rank = rank_loss(
                    l_all[pa[batch]], l_all[pb[batch]], py[batch], margin, beta[batch]
                )
                l_gt = model(z[gt_idx]) if config.clean_reg and z_in is not z else l_all[gt_idx]
                l_reg = reg_loss(l_gt, gt_k, config.huber_delta, reg_weight)
                l_mode = None
                if len(mode_idx):
                    l_mode = mode_loss(
                        l_all[mode_idx], mode_y, log_threshold, config.mode_temperature
                    )
                loss = total_loss(
                    l_rank, l_reg, config.lambda_rank, config.lambda_reg, l_mode, config.lambda_mode
                )
                optimizer.zero_grad(set_to_none=True)
                loss.backward()
                optimizer.step()
                scheduler.step()
                sums["rank"] += l_rank.item() / steps_per_epoch
                sums["reg"] += l_reg.item() / steps_per_epoch
            history.append({"epoch": epoch, "rank": sums["rank"], "reg": sums["reg"]})
            if bar is not None:
                bar.set_postfix(rank=f"{sums['rank']:.3f}", reg=f"{sums['reg']:.3f}")
        model.eval()
    finally:
        torch.set_num_threads(previous_threads)
    return TrainResult(model, history, time.perf_counter() - start)


def _plain(value):
    """Plain Python types only, so that torch.load(weights_only=True) accepts the file."""
    return json.loads(json.dumps(value, default=float))


def save_checkpoint(
    path: Path,
    model: StiffNet,
    encoder_id: str,
    config: TrainConfig,
    data_hash: str,
    metrics: dict,
    command: str,
) -> None:
    payload = {
        "format": CHECKPOINT_FORMAT,
        "encoder_id": encoder_id,
        "embedding_dim": model.in_dim,
        "hidden": list(model.hidden),
        "dropout": model.dropout,
        "state_dict": {k: v.detach().clone() for k, v in model.state_dict().items()},
        "data_hash": data_hash,
        "metrics": _plain(metrics),
        "train_config": {
            k: (list(v) if isinstance(v, tuple) else v) for k, v in asdict(config).items()
        },
        "command": command,
        "torch_version": str(torch.__version__),
    }
    with atomic_output(path) as handle:
        torch.save(payload, handle)


def load_checkpoint(path: Path) -> tuple[StiffNet, dict]:
    path = Path(path)
    if not path.is_file():
        raise CheckpointNotFoundError(
            f"StiffNET checkpoint not found: {path}\n  create it with: {train_command(path)}"
        )
    try:
        payload = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as exc:
        reason = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise CheckpointFormatError(f"cannot read StiffNET checkpoint {path}: {reason}") from exc
    required = ("format", "encoder_id", "embedding_dim", "hidden", "state_dict")
    if not isinstance(payload, dict) or any(k not in payload for k in required):
        raise CheckpointFormatError(f"{path} is not a StiffNET checkpoint (missing fields)")
    if payload["format"] != CHECKPOINT_FORMAT:
        raise CheckpointFormatError(
            f"{path}: checkpoint format {payload['format']!r}, expected {CHECKPOINT_FORMAT!r}"
        )
    model = StiffNet(
        int(payload["embedding_dim"]), tuple(payload["hidden"]), float(payload.get("dropout", 0.0))
    )
    try:
        model.load_state_dict(payload["state_dict"])
    except RuntimeError as exc:
        raise CheckpointFormatError(
            f"{path}: weights do not fit the recorded architecture"
        ) from exc
    model.eval()
    return model, payload


def check_compatible(meta: dict, encoder_id: str, dim: int, path: Path | str) -> None:
    if meta["encoder_id"] != encoder_id or int(meta["embedding_dim"]) != dim:
        raise CheckpointMismatchError(
            f"checkpoint {path} was trained with encoder {meta['encoder_id']!r} "
            f"(dim {meta['embedding_dim']}) but the runtime encoder is {encoder_id!r} (dim {dim}); "
            f"refusing to use it. Train one for this encoder: stiffnet train --encoder "
            f"{encoder_id.split(':', 1)[0]} --out PATH"
        )
