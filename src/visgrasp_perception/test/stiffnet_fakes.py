"""Shared fakes for the StiffNET tests."""

import hashlib

import numpy as np


def fake_embed(dim=32):
    """Deterministic unit-norm pseudo-embedding per text (stands in for the frozen encoder)."""

    def embed(texts):
        rows = []
        for text in texts:
            seed = int(hashlib.sha256(text.encode()).hexdigest()[:8], 16)
            rows.append(np.random.default_rng(seed).normal(size=dim))
        z = np.array(rows, dtype=np.float32).reshape(len(texts), dim)
        return z / np.maximum(np.linalg.norm(z, axis=1, keepdims=True), 1e-12)

    return embed
