"""``uav-export --policy NAME [--model FILE] [--agents J] [--onnx DIR] [--numpy]``: a learned
navigator's networks for runtimes without torch.

``--onnx DIR``: the value and SINR networks as ONNX files with their normalisation inside, and
``inputs.json`` saying what each input column holds (``uav_nav_policy.networks.export``). ``--numpy``:
their numpy form beside the model file (``model.npz``, as training writes it), which a policy
node loads instead of the ``.pt`` so that it never imports torch (``uav_nav_policy.networks.inference``).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from uav_msgs_py.cli import fail, parse_args
from uav_nav_policy.networks.nets import ModelFileError, RltcwModel
from uav_nav_policy.policies.registry import SHIPPED_MODELS, shipped_model

PROG = "uav-export"


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog=PROG, description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--policy", required=True, help=f"a learned policy: {', '.join(SHIPPED_MODELS)}")
    p.add_argument("--model", type=Path, help="model file (default: the policy's shipped one)")
    p.add_argument("--agents", type=int, default=2, help="fleet size (picks the shipped model)")
    p.add_argument("--onnx", type=Path, metavar="DIR", help="write the ONNX files here")
    p.add_argument("--numpy", action="store_true",
                   help="write the numpy form beside the model file (what a torch-free node loads)")
    return p


def main(argv: list[str] | None = None) -> int:
    args = parse_args(build_parser(), argv)
    if isinstance(args, int):
        return args
    if args.onnx is None and not args.numpy:
        return fail(PROG, "give --onnx DIR, --numpy or both")
    if args.policy not in SHIPPED_MODELS:
        return fail(PROG, f"{args.policy!r} has no networks to export; choose from "
                    f"{', '.join(SHIPPED_MODELS)}")
    path = args.model or shipped_model(args.policy, args.agents)
    try:
        model = RltcwModel.load(path)
    except ModelFileError as exc:
        return fail(PROG, str(exc))
    written = []
    if args.onnx is not None:
        from uav_nav_policy.networks.export import export_onnx

        written += export_onnx(model, args.onnx, source=str(path))
    if args.numpy:
        from uav_nav_policy.networks.inference import write_frozen

        written.append(write_frozen(model, Path(path).with_suffix(".npz"), source=path))
    for file in written:
        print(f"{PROG}: wrote {file}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
