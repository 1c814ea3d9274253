"""Midas-Net baseline (Festor et al. 2022): a bidirectional LSTM over the same windows.

The last hidden states of both directions are concatenated and passed through a small FC head.
Input z-scoring is kept as buffers, as in MindEyeNet, so both read the same checkpoint format.
"""

from __future__ import annotations

import torch
from torch import nn

DEFAULT_CONFIG = {"window": 30, "hidden_size": 32, "num_layers": 1, "hidden": 32, "dropout": 0.1}


class MidasNet(nn.Module):
    def __init__(self, window: int = 30, hidden_size: int = 32, num_layers: int = 1,
                 hidden: int = 32, dropout: float = 0.1, in_features: int = 3):
        super().__init__()
        self.register_buffer("mean", torch.zeros(in_features))
        self.register_buffer("std", torch.ones(in_features))
        self.lstm = nn.LSTM(in_features, hidden_size, num_layers=num_layers, batch_first=True,
                            bidirectional=True, dropout=dropout if num_layers > 1 else 0.0)
        self.head = nn.Sequential(nn.Linear(2 * hidden_size, hidden), nn.ReLU(),
                                  nn.Dropout(dropout), nn.Linear(hidden, 1))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        """(B, T, F) -> (B,) logits."""
        x = (x - self.mean) / self.std
        _, (h, _) = self.lstm(x)
        last = torch.cat([h[-2], h[-1]], dim=1)
        return self.head(last).squeeze(-1)
