"""The paper's intent network (Zhang et al., MindEye-OmniAssist), as DESIGN.md describes it.

Input (bs, sw, 3) windows of [gx, gy, ratio]. Two branches:
- multi-scale 1-D convolutions with kernels 3, 7 and 13, concatenated on the channel axis and
  weighted by channel attention (squeeze-and-excitation), then average-pooled over time;
- a linear embedding plus sinusoidal positional encoding, a Transformer encoder, average-pooled.
Both are concatenated and passed through a fully connected head; the sigmoid is applied by the
caller (training uses BCE-with-logits, which is the same model, numerically safer).

Sizes are small on purpose (about 25k parameters): a batch of 5 windows scores in about a
millisecond on one CPU thread. The input is z-scored with the training set's mean/std, kept
as buffers so the checkpoint carries them.
"""

from __future__ import annotations

import math

import torch
from torch import nn

DEFAULT_CONFIG = {"window": 30, "conv_channels": 16, "kernels": [3, 7, 13], "attn_reduction": 4,
                  "d_model": 32, "n_heads": 4, "n_layers": 2, "ff_dim": 64, "hidden": 32,
                  "dropout": 0.1}


def sinusoidal_encoding(length: int, dim: int) -> torch.Tensor:
    pos = torch.arange(length, dtype=torch.float32)[:, None]
    div = torch.exp(torch.arange(0, dim, 2, dtype=torch.float32) * (-math.log(10000.0) / dim))
    pe = torch.zeros(length, dim)
    pe[:, 0::2] = torch.sin(pos * div)
    pe[:, 1::2] = torch.cos(pos * div)
    return pe


class ChannelAttention(nn.Module):
    """Squeeze-and-excitation over channels: global mean over time -> FC -> ReLU -> FC -> sigmoid."""

    def __init__(self, channels: int, reduction: int):
        super().__init__()
        hidden = max(1, channels // reduction)
        self.fc = nn.Sequential(nn.Linear(channels, hidden), nn.ReLU(),
                                nn.Linear(hidden, channels), nn.Sigmoid())

    def forward(self, x: torch.Tensor) -> torch.Tensor:  # (B, C, T)
        return x * self.fc(x.mean(dim=-1)).unsqueeze(-1)


class MindEyeNet(nn.Module):
    def __init__(self, window: int = 30, conv_channels: int = 16, kernels=(3, 7, 13),
                 attn_reduction: int = 4, d_model: int = 32, n_heads: int = 4, n_layers: int = 2,
                 ff_dim: int = 64, hidden: int = 32, dropout: float = 0.1, in_features: int = 3):
        super().__init__()
        self.register_buffer("mean", torch.zeros(in_features))
        self.register_buffer("std", torch.ones(in_features))
        self.convs = nn.ModuleList(
            nn.Conv1d(in_features, conv_channels, k, padding=k // 2) for k in kernels)
        channels = conv_channels * len(kernels)
        self.attention = ChannelAttention(channels, attn_reduction)
        self.embed = nn.Linear(in_features, d_model)
        self.register_buffer("pe", sinusoidal_encoding(window, d_model))
        layer = nn.TransformerEncoderLayer(d_model, n_heads, ff_dim, dropout, batch_first=True)
        self.encoder = nn.TransformerEncoder(layer, n_layers, enable_nested_tensor=False)
        self.head = nn.Sequential(nn.Linear(channels + d_model, hidden), nn.ReLU(),
                                  nn.Dropout(dropout), nn.Linear(hidden, 1))
        self._fused: tuple[torch.Tensor, torch.Tensor] | None = None

    def fuse_convs(self) -> None:
        """For inference: the three convolutions as one, with each kernel zero-padded to the
        largest and centred. The same function, one call instead of three (about 10% of a
        small batch's time). Training (`.train()`) ignores it; call again after new weights."""
        k_max = max(c.kernel_size[0] for c in self.convs)
        weights, biases = [], []
        for conv in self.convs:
            pad = (k_max - conv.kernel_size[0]) // 2
            weights.append(nn.functional.pad(conv.weight.detach(), (pad, pad)))
            biases.append(conv.bias.detach())
        self._fused = (torch.cat(weights), torch.cat(biases))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        """(B, T, F) -> (B,) logits."""
        x = (x - self.mean) / self.std
        c = x.transpose(1, 2)
        if self._fused is not None and not self.training:
            weight, bias = self._fused
            c = torch.relu(nn.functional.conv1d(c, weight, bias, padding=weight.shape[-1] // 2))
        else:
            c = torch.cat([torch.relu(conv(c)) for conv in self.convs], dim=1)
        conv_pooled = self.attention(c).mean(dim=-1)
        t = self.encoder(self.embed(x) + self.pe[: x.shape[1]])
        trans_pooled = t.mean(dim=1)
        return self.head(torch.cat([conv_pooled, trans_pooled], dim=1)).squeeze(-1)
