"""The pass surrogate's network (torch): a dilated residual 1-D convolution along the track.

Each output position sees ± ``receptive_field`` supports (the vehicle's length and the
response of its suspension to long waves); convolutions make the map translation-equivariant,
so the same weights serve models of any length on the same support spacing. The vehicle's
extremes are per-position proxies reduced over the evaluation window (max or min), which is
how the physics defines those indices.

Weights are saved as plain tensors and Python numbers (:func:`save_weights`) and loaded with
``torch.load(weights_only=True)``: loading never executes code from the file.

Inference in the environments goes through :class:`InferenceNet`: the same network as
explicit matrix products on shifted views of each layer, one independent product per state.
On CPU it is ~1.3–1.45× faster than the modules for the batches of 1–3 that most rounds of a
vector env hold (about equal at 16) and *batch-invariant*: a state's outputs are
bit for bit the same whatever else is in its batch (the convolution modules' are not), so a
batched vector env gives the numbers of one env stepped alone. Its outputs equal the modules'
to float32 rounding (relative 1e-6).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import torch
from torch import nn

from track_env.surrogate.features import (
    INPUT_CHANNELS,
    N_PROFILE_TARGETS,
    SCALAR_REDUCTIONS,
    TARGET_CHANNELS,
    Grid,
)

__all__ = ["WEIGHTS_FORMAT", "InferenceNet", "PassNet", "load_weights", "predict", "save_weights"]

WEIGHTS_FORMAT = 1


class _Block(nn.Module):
    """GELU → dilated conv → GELU → 1×1 conv, added to its input."""

    def __init__(self, width: int, kernel: int, dilation: int) -> None:
        super().__init__()
        pad = dilation * (kernel - 1) // 2
        self.conv = nn.Conv1d(width, width, kernel, dilation=dilation, padding=pad)
        self.mix = nn.Conv1d(width, width, 1)
        self.act = nn.GELU()

    def forward(self, h: torch.Tensor) -> torch.Tensor:
        return h + self.mix(self.act(self.conv(self.act(h))))


class PassNet(nn.Module):
    """Static state (scaled, :data:`INPUT_CHANNELS`) → dynamic envelopes and vehicle extremes.

    Args:
        width: channels of the hidden layers.
        kernel: convolution kernel size (odd).
        dilations: one residual block per entry.
    """

    def __init__(
        self, width: int = 64, kernel: int = 5, dilations: tuple[int, ...] = (1, 2, 4, 8, 16, 32)
    ) -> None:
        super().__init__()
        if kernel % 2 != 1 or kernel < 1:
            raise ValueError(f"kernel = {kernel!r}; allowed: an odd integer ≥ 1")
        self.arch = {"width": int(width), "kernel": int(kernel), "dilations": list(dilations)}
        self.inp = nn.Conv1d(len(INPUT_CHANNELS), width, 1)
        self.blocks = nn.ModuleList(_Block(width, kernel, d) for d in dilations)
        self.out = nn.Conv1d(width, len(TARGET_CHANNELS), 1)

    @property
    def receptive_field(self) -> int:
        """Supports on each side an output depends on."""
        k = self.arch["kernel"]
        return sum(d * (k - 1) // 2 for d in self.arch["dilations"])

    def forward(
        self, x: torch.Tensor, in_window: torch.Tensor
    ) -> tuple[torch.Tensor, torch.Tensor]:
        """Profiles ``(B, 6, n)`` and window-reduced scalars ``(B, 3)``.

        Args:
            x: ``(B, len(INPUT_CHANNELS), n)`` scaled inputs.
            in_window: ``(n,)`` bool, the evaluation window.
        """
        h = self.inp(x)
        for block in self.blocks:
            h = block(h)
        y = self.out(h)
        profiles = y[:, :N_PROFILE_TARGETS]
        scalars = []
        for channel, how in SCALAR_REDUCTIONS.items():
            v = y[:, channel][:, in_window]
            scalars.append(v.amax(dim=1) if how == "max" else v.amin(dim=1))
        return profiles, torch.stack(scalars, dim=1)


class InferenceNet:
    """:class:`PassNet`'s forward for inference: matrix products, batch-invariant, no autograd.

    Each dilated convolution y[o, t] = b[o] + Σ_j Σ_c W[o, c, j]·x[c, t + j·d − pad] is the sum
    over its taps j of one product W[:, :, j]·(x padded, shifted by j·d) — views, no copies —
    made per state (``torch.baddbmm`` on a broadcast weight), so no state's arithmetic depends
    on the batch. GELU as the modules' (exact erf form).

    Args:
        net: a trained network (its current weights are copied).
    """

    def __init__(self, net: PassNet) -> None:
        def copy(t: torch.Tensor) -> torch.Tensor:
            return t.detach().contiguous().clone()

        def dense(conv: nn.Conv1d) -> tuple[torch.Tensor, torch.Tensor]:
            return copy(conv.weight[:, :, 0]), copy(conv.bias[:, None])

        self.arch = dict(net.arch)
        self.inp = dense(net.inp)
        self.out = dense(net.out)
        self.blocks = [
            (
                [copy(b.conv.weight[:, :, j]) for j in range(b.conv.kernel_size[0])],
                copy(b.conv.bias[:, None]),
                dense(b.mix),
                int(b.conv.dilation[0]),
                int(b.conv.padding[0]),
            )
            for b in net.blocks
        ]
        # broadcast views of the weights per batch size: a round's size repeats (at most
        # one entry per size up to the number of envs), and 38 views a call add up
        self._expanded: dict[int, tuple] = {}

    def _weights_for(self, count: int) -> tuple:
        """Every weight matrix broadcast to ``count`` states (views, made once per count)."""
        ws = self._expanded.get(count)
        if ws is None:

            def w(t: torch.Tensor) -> torch.Tensor:
                return t.expand(count, -1, -1)

            blocks = tuple(
                ([w(t) for t in taps], bias, (w(mix_w), mix_b), d, p)
                for taps, bias, (mix_w, mix_b), d, p in self.blocks
            )
            ws = self._expanded[count] = (w(self.inp[0]), blocks, w(self.out[0]))
        return ws

    def __call__(
        self, x: torch.Tensor, in_window: torch.Tensor
    ) -> tuple[torch.Tensor, torch.Tensor]:
        """Profiles ``(B, 6, n)`` and window-reduced scalars ``(B, 3)`` (as ``PassNet.forward``)."""
        n = x.shape[-1]
        gelu, pad = nn.functional.gelu, nn.functional.pad
        inp_w, blocks, out_w = self._weights_for(x.shape[0])
        with torch.inference_mode():
            h = torch.baddbmm(self.inp[1], inp_w, x)
            for taps, bias, (mix_w, mix_b), d, p in blocks:
                a = pad(gelu(h), (p, p))
                y = torch.baddbmm(bias, taps[0], a[:, :, :n])
                for j in range(1, len(taps)):
                    y = torch.baddbmm(y, taps[j], a[:, :, j * d : j * d + n])
                h = torch.baddbmm(h, mix_w, gelu(y)).add_(mix_b)
            y = torch.baddbmm(self.out[1], out_w, h)
            profiles = y[:, :N_PROFILE_TARGETS]
            scalars = []
            for channel, how in SCALAR_REDUCTIONS.items():
                v = y[:, channel][:, in_window]
                scalars.append(v.amax(dim=1) if how == "max" else v.amin(dim=1))
            return profiles, torch.stack(scalars, dim=1)


def predict(net: PassNet, grid: Grid, x: np.ndarray, batch: int = 256) -> tuple[np.ndarray, ...]:
    """Scaled profiles ``(N, 6, n)`` and scalars ``(N, 3)`` for inputs ``x``."""
    mask = torch.as_tensor(grid.in_window)
    outs_p, outs_s = [], []
    with torch.no_grad():
        for i in range(0, len(x), batch):
            p, s = net(torch.as_tensor(x[i : i + batch]), mask)
            outs_p.append(p.numpy())
            outs_s.append(s.numpy())
    return np.concatenate(outs_p), np.concatenate(outs_s)


def save_weights(net: PassNet, path: str | Path, meta: dict[str, Any]) -> None:
    """Write the network's tensors, architecture and ``meta`` (plain types only) to ``path``."""
    payload = {
        "format": WEIGHTS_FORMAT,
        "arch": net.arch,
        "state_dict": {k: v.detach().cpu().contiguous() for k, v in net.state_dict().items()},
        "meta": meta,
    }
    tmp = Path(str(path) + ".tmp")
    torch.save(payload, tmp)
    tmp.replace(path)


def load_weights(path: str | Path) -> tuple[PassNet, dict[str, Any]]:
    """The network (eval mode) and metadata stored at ``path``, loaded without running code.

    Raises:
        FileNotFoundError: no file there.
        ValueError: not a pass-surrogate weights file of this format.
    """
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"no surrogate weights at {path}")
    payload = torch.load(path, map_location="cpu", weights_only=True)
    if not isinstance(payload, dict) or payload.get("format") != WEIGHTS_FORMAT:
        raise ValueError(f"{path}: not pass-surrogate weights of format {WEIGHTS_FORMAT}")
    arch = payload["arch"]
    net = PassNet(arch["width"], arch["kernel"], tuple(arch["dilations"]))
    net.load_state_dict(payload["state_dict"])
    net.eval()
    return net, payload["meta"]
