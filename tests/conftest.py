"""Shared fixtures: small random policies and dynamics models, so unit tests never need data/."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from rts_tutorial.policy import Policy


@pytest.fixture
def tiny_policy() -> Policy:
    torch.manual_seed(0)
    pol = Policy(11, 3, (16, 16), -np.ones(3), np.ones(3))
    pol.eval()
    for p in pol.parameters():
        p.requires_grad_(False)
    return pol
