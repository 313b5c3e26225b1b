"""StiffNET losses, margin network and a tiny training run (no ROS, no real encoder)."""

import math

import pytest
import torch
from stiffnet_fakes import fake_embed
from visgrasp_perception.stiffnet.data import Dataset, Pair
from visgrasp_perception.stiffnet.model import MarginNet, StiffNet, rank_loss, reg_loss, total_loss
from visgrasp_perception.stiffnet.train import TrainConfig, train


def test_hinge_zero_when_ordered_beyond_margin():
    l_a, l_b = torch.tensor([5.0, -1.0]), torch.tensor([1.0, 3.0])
    harder = torch.tensor([1.0, -1.0])  # a harder in pair 0, b harder in pair 1
    margin = torch.tensor([1.0, 1.0])
    beta = torch.tensor([1.0, 0.5])
    assert rank_loss(l_a, l_b, harder, margin, beta).item() == 0.0


def test_hinge_positive_inside_margin_or_misordered():
    margin, beta = torch.tensor([1.0]), torch.tensor([0.8])
    inside = rank_loss(torch.tensor([1.5]), torch.tensor([1.0]), torch.tensor([1.0]), margin, beta)
    assert inside.item() == pytest.approx(0.8 * (1.0 - 0.5))
    wrong = rank_loss(torch.tensor([0.0]), torch.tensor([2.0]), torch.tensor([1.0]), margin, beta)
    assert wrong.item() == pytest.approx(0.8 * 3.0)
    zero_conf = rank_loss(
        torch.tensor([0.0]), torch.tensor([2.0]), torch.tensor([1.0]), margin, torch.tensor([0.0])
    )
    assert zero_conf.item() == 0.0


def test_huber_quadratic_then_linear_in_log_space():
    k_true = torch.tensor([1.0, 1.0])  # log k* = 0 (up to eps)
    pred = torch.tensor([0.5, 3.0])
    expected = (0.5 * 0.5**2 + (3.0 - 0.5)) / 2  # delta 1: quadratic below 1, linear above
    assert reg_loss(pred, k_true, delta=1.0).item() == pytest.approx(expected, abs=1e-6)
    exact = reg_loss(torch.log(torch.tensor([200.0, 1e-4])), torch.tensor([200.0, 1e-4]))
    assert exact.item() == pytest.approx(0.0, abs=1e-6)
    weighted = reg_loss(pred, k_true, 1.0, weight=torch.tensor([1.0, 0.0]))
    assert weighted.item() == pytest.approx(0.125, abs=1e-6)


def test_total_loss_weights():
    assert total_loss(torch.tensor(2.0), torch.tensor(3.0), 0.5, 2.0).item() == pytest.approx(7.0)


def test_margin_network_cannot_go_negative():
    torch.manual_seed(0)
    net = MarginNet(8, floor=0.1)
    with torch.no_grad():  # drive the raw output strongly negative
        for p in net.parameters():
            p.fill_(-50.0)
    z1, z2 = torch.randn(64, 8), torch.randn(64, 8)
    margins = net(z1, z2, torch.rand(64) * 10)
    assert torch.all(margins >= 0.1)
    assert torch.all(torch.isfinite(margins))
    with pytest.raises(ValueError):
        MarginNet(8, floor=0.0)


def test_stiffnet_output_is_log_modulus_plus_bias():
    net = StiffNet(4, (8,), 0.0, init_bias=math.log(2.5))
    with torch.no_grad():
        net.f[-1].weight.zero_()
    out = net(torch.randn(3, 4))
    assert torch.allclose(out, torch.full((3,), math.log(2.5)))


def tiny_dataset():
    gt = {f"obj{i}": 10.0 ** (i - 5) for i in range(10)}
    curated = {f"cur{i}": 1 + i % 8 for i in range(6)}
    pairs = [
        Pair(f"obj{i}", f"obj{j}", 1 if i > j else -1, 1.0, "derived_from_ground_truth")
        for i in range(10)
        for j in range(10)
        if i != j
    ]
    pairs += [
        Pair(f"cur{i}", f"obj{j}", 1 if curated[f"cur{i}"] > j else -1, 0.5, "curated")
        for i in range(6)
        for j in range(10)
    ]
    return Dataset(gt, {}, curated, pairs, heldout=set())


def test_tiny_training_lowers_both_losses_and_is_deterministic():
    config = TrainConfig(epochs=80, batch_pairs=32, lr=1e-2, hidden=(32,), input_noise=0.0)
    first = train(tiny_dataset(), fake_embed(), config)
    rank0, reg0 = first.history[0]["rank"], first.history[0]["reg"]
    rank1, reg1 = first.history[-1]["rank"], first.history[-1]["reg"]
    assert rank1 < 0.5 * rank0
    assert reg1 < 0.2 * reg0
    second = train(tiny_dataset(), fake_embed(), config)
    for key, value in first.model.state_dict().items():
        assert torch.equal(value, second.model.state_dict()[key]), key
