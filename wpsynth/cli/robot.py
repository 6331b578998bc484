"""``wpsynth robot [init]`` and ``wpsynth library init``: a robot file from a URDF, its
summary, and a library file scaled to it.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from ..errors import WpsynthError
from .common import pairs


def init_options(args: argparse.Namespace):
    """The :class:`~..model.robot_init.InitOptions` of ``robot init``'s flags."""
    from ..model.robot import LimitOverride
    from ..model.robot_init import InitOptions

    limits: dict[str, dict] = {}
    for flag, key, conv in (
        ("--position", "position", lambda x: tuple(float(y) for y in x.split(","))),
        ("--velocity", "velocity", float),
        ("--effort", "effort", float),
    ):
        for j, v in pairs(getattr(args, key), flag, conv).items():
            limits.setdefault(j, {})[key] = v
    two = lambda v, flag: tuple(v.split(",")) if v else None  # noqa: E731
    for flag, v in (("--feet", args.feet), ("--sole-frames", args.sole_frames)):
        if v and len(v.split(",")) != 2:
            raise WpsynthError(f"{flag} {v!r}: expected LEFT,RIGHT")
    return InitOptions(
        name=args.name,
        srdf=("" if args.no_srdf else args.srdf),
        feet=two(args.feet, "--feet"),
        sole_frames=two(args.sole_frames, "--sole-frames"),
        sole_from_geometry=args.sole_from_geometry,
        inset=None if args.inset is None else args.inset / 1000.0,
        pairs=pairs(args.pair, "--pair", str),
        lock=pairs(args.lock, "--lock"),
        mirror_locked=args.mirror_locked,
        track_width=args.track_width,
        hip_height_ratio=args.hip_height_ratio,
        limits={j: LimitOverride(**v) for j, v in limits.items()},
        friction=args.friction,
        snap_angles=args.snap_angles,
    )


def cmd_robot_init(args: argparse.Namespace) -> int:
    """``wpsynth robot init SOURCE -o FILE``: work out and write a robot file."""
    from ..model.robot_init_file import init_robot, robot_file_text

    if not args.source or not args.output:
        raise WpsynthError("usage: wpsynth robot init SOURCE -o problems/<name>/robot.toml")
    out = Path(args.output)
    if out.exists() and not args.force:
        raise WpsynthError(f"{out}: exists (give --force to overwrite)")
    res = init_robot(args.source, out, init_options(args))
    for topic, lines in res.notes.items():
        for line in lines:
            print(f"{topic:8s} {line}")
    argv = sys.argv[3:] if sys.argv[1:3] == ["robot", "init"] else [args.source, "..."]
    command = "wpsynth robot init " + " ".join(argv)
    text = robot_file_text(res, out, command)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(text)
    print(f"wrote {out}; check it with: wpsynth robot {out}")
    return 0


def cmd_library(args: argparse.Namespace) -> int:
    """``wpsynth library init FOLDER``: write FOLDER/library.toml scaled to its robot."""
    from ..library.scaling import library_text

    out = Path(args.folder) / "library.toml"
    if out.exists() and not args.force:
        raise WpsynthError(f"{out}: exists (give --force to overwrite)")
    text = library_text(args.folder)
    out.write_text(text)
    print("".join(ln[2:] + "\n" for ln in text.splitlines() if ln.startswith("# ")), end="")
    print(f"wrote {out}")
    return 0


def cmd_robot(args: argparse.Namespace) -> int:
    """Print a robot summary (``wpsynth robot init ...`` writes a robot file)."""
    from ..model.robot import load_robot

    if args.robot == "init":
        return cmd_robot_init(args)
    if args.source:
        raise WpsynthError(f"wpsynth robot: unexpected argument {args.source!r}")

    b = load_robot(args.robot)
    s = b.summary()
    com = s["com"]
    print(f"robot            {s['name']}  ({args.robot})")
    print(f"mass             {s['mass']:.3f} kg")
    print(f"height           {s['height']:.3f} m (highest link origin or visual top, nominal)")
    print(
        f"leg DoF          left {s['leg_dof']['left']}, right {s['leg_dof']['right']} "
        f"({s['n_joints']} actuated joints)"
    )
    print(f"foot             {s['foot_size'][0]:.3f} x {s['foot_size'][1]:.3f} m (length x width)")
    print(f"track width      {s['track_width']:.4f} m (nominal posture)")
    print(
        f"CoM (nominal)    x {com[0]:+.4f}  y {com[1]:+.4f}  z {com[2]:.4f} m "
        "(base above the world origin, soles flat on the floor)"
    )
    verdict = "statically stable" if s["statically_stable"] else "NOT statically stable"
    print(
        f"nominal posture  {verdict}: FCoM {1000 * s['static_margin']:.1f} mm inside the "
        "double-support polygon"
    )
    print(f"friction         {b.friction}")
    return 0


def add_parsers(sub) -> None:
    """``wpsynth robot [init]`` and ``wpsynth library init``."""
    r = sub.add_parser(
        "robot", help="print a robot summary, or `robot init SOURCE -o FILE` to write a robot file"
    )
    r.add_argument("robot", help="robot file (problems/<robot>/robot.toml), or `init`")
    r.add_argument("source", nargs="?", help="init: a URDF path or example-robot-data:<path>")
    _robot_init_flags(r.add_argument_group("robot init (every guess is printed; see the file)"))
    r.set_defaults(func=cmd_robot)
    li = sub.add_parser("library", help="`library init FOLDER`: a library.toml scaled to its robot")
    li.add_argument("action", choices=["init"])
    li.add_argument("folder", help="robot folder with a robot.toml (problems/<robot>)")
    li.add_argument("--force", action="store_true", help="overwrite an existing library.toml")
    li.set_defaults(func=cmd_library)


def _robot_init_flags(g) -> None:
    """The flags of ``robot init`` (every guess it makes can be overridden)."""
    g.add_argument("-o", "--output", help="robot file to write (problems/<name>/robot.toml)")
    g.add_argument("--force", action="store_true", help="overwrite an existing file")
    g.add_argument("--name", help="robot name (default: the output folder's name)")
    g.add_argument("--srdf", help="SRDF with the reference posture (default: found beside)")
    g.add_argument("--no-srdf", action="store_true", help="lock at zero, ignore any SRDF")
    g.add_argument("--feet", metavar="LEFT,RIGHT", help="the links that end the two legs")
    g.add_argument("--sole-frames", metavar="LEFT,RIGHT", help="existing sole frames to use")
    g.add_argument(
        "--sole-from-geometry", action="store_true", help="new sole frames on the feet's faces"
    )
    g.add_argument(
        "--inset", type=float, metavar="MM", help="foot rectangle inset [mm] (mesh 3, box 0)"
    )
    g.add_argument("--pair", action="append", metavar="LEFT=RIGHT", help="mirror partner")
    g.add_argument("--lock", action="append", metavar="JOINT=RAD", help="locked position")
    g.add_argument(
        "--mirror-locked", action="store_true", help="right/centre locks: mirror of the left's"
    )
    g.add_argument("--track-width", type=float, metavar="M", help="nominal track width [m]")
    g.add_argument(
        "--hip-height-ratio", type=float, metavar="R", help="nominal / straight hip height (0.953)"
    )
    g.add_argument("--position", action="append", metavar="JOINT=LO,HI", help="limit override")
    g.add_argument("--velocity", action="append", metavar="JOINT=RAD_S", help="limit override")
    g.add_argument("--effort", action="append", metavar="JOINT=NM", help="limit override")
    g.add_argument("--friction", type=float, default=0.7, help="friction coefficient (0.7)")
    g.add_argument(
        "--snap-angles",
        type=float,
        metavar="RAD",
        help="snap URDF angles this close to a multiple of pi/2 (default: 1e-5 where that makes "
        "the legs mirror images, else 0)",
    )
