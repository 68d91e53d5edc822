"""The `vphri` command line."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from .errors import VphriError


def _cmd_frame(args: argparse.Namespace) -> int:
    import mujoco
    import numpy as np

    from .assets import load_model
    from .render import still_frame

    model = load_model(args.model)
    data = mujoco.MjData(model)
    if model.nkey:
        mujoco.mj_resetDataKeyframe(model, data, 0)
    image = still_frame(model, data, camera=args.camera, width=args.width, height=args.height)
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_name(f".{out.name}.tmp.png")
    import matplotlib.image

    matplotlib.image.imsave(tmp, np.asarray(image))
    tmp.replace(out)
    print(f"wrote {out} ({args.width}x{args.height}, camera {args.camera!r})")
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="vphri", description=__doc__)
    sub = parser.add_subparsers(dest="command", required=True)
    frame = sub.add_parser("frame", help="render a still frame of a model's home pose offscreen")
    frame.add_argument("--model", default="scene", help="bundled model name or .xml path (default: scene)")
    frame.add_argument("--camera", default="overview", help="camera name (default: overview)")
    frame.add_argument("--width", type=int, default=1280)
    frame.add_argument("--height", type=int, default=720)
    frame.add_argument("--out", default="vphri-out/frame.png", help="output PNG (default: vphri-out/frame.png)")
    frame.set_defaults(func=_cmd_frame)
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except VphriError as exc:
        print(f"vphri: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    raise SystemExit(main())
