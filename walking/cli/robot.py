"""``rotto robot list|show|init``: what rotto makes of a robot, and its spec file to edit."""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path
from typing import Any

from rotto_dyn.errors import OutputError
from rotto_dyn.files import atomic, claim_output
from walking.cli.options import (
    EXIT_OK,
    add_json,
    add_output,
    add_spec_options,
    robot_from_args,
)


def describe(robot: Any) -> dict[str, Any]:
    """What rotto found and inferred of a robot, and how (the ``--json`` document)."""
    spec = robot.spec
    contacts: dict[str, Any] | None = None
    if spec.contacts is not None:
        contacts = {
            side: {
                "kind": c.kind,
                "sole": [list(p) for p in c.sole],
                "pivot": list(c.pivot),
                "source": c.source,
            }
            for side, c in spec.contacts.items()
        }
    ladder = []
    if spec.ladder:
        from ballistic.dofsets import stage_dofs

        for dofs, stage in stage_dofs(robot).items():
            ladder.append(
                {
                    "name": stage.name,
                    "dofs": dofs,
                    "joints": list(stage.joints),
                    "pivot": list(stage.pivot),
                    "description": stage.description,
                }
            )
    mirror = None
    if spec.mirror is not None:
        pairs = sorted({tuple(sorted((a, b))) + (s,) for a, (b, s) in spec.mirror.items()})
        mirror = {"pairs": [{"joint": a, "mirror": b, "sign": s} for a, b, s in pairs]}
    return {
        "name": spec.name,
        "urdf": str(robot.path or spec.urdf),
        "parameters_hash": robot.parameters_hash,
        "base": spec.base,
        "nq": robot.nq,
        "nv": robot.nv,
        "mass_kg": robot.total_mass,
        "gravity": spec.gravity,
        "slope": spec.slope,
        "joints": robot.actuated_joint_names,
        "locked": dict(spec.locked),
        "limits": {k: list(v) for k, v in robot.limits.items()},
        "feet": dict(spec.feet) if spec.feet else None,
        "contacts": contacts,
        "mirror": mirror,
        "ladder": ladder,
        "sources": dict(spec.sources),
        "notes": list(robot.notes),
    }


def cmd_show(args: argparse.Namespace) -> int:
    args.model = args.robot_name
    robot = robot_from_args(args)
    doc = describe(robot)
    if args.frames:
        doc["frames"] = sorted({f.name for f in robot.model.frames})
    if args.json:
        print(json.dumps(doc, indent=2))
        return EXIT_OK
    src = doc["sources"]
    print(f"{doc['name']}: {doc['urdf']} (parameters hash {doc['parameters_hash']})")
    print(
        f"  {doc['base']} base, nq = {doc['nq']}, nv = {doc['nv']}, mass {doc['mass_kg']:.4g} kg, "
        f"g = {doc['gravity']:g} m/s^2, slope {math.degrees(doc['slope']):g} deg"
    )
    print(f"  joints (Pinocchio's order): {', '.join(doc['joints']) or '-'}")
    if doc["locked"]:
        print(f"  locked ({src.get('locked', 'given')}): "
              + ", ".join(f"{k} = {v:.4g} rad" for k, v in doc["locked"].items()))  # fmt: skip
    print(f"  feet: {doc['feet'] or '-'}   [{src.get('feet', 'given' if doc['feet'] else '-')}]")
    for side, c in (doc["contacts"] or {}).items():
        if c["kind"] == "flat":
            corners = " ".join(f"({x:+.4f}, {y:+.4f})" for x, y in c["sole"])
            print(f"  {side} sole [m, in {doc['feet'][side]}]: {corners}")
        else:
            print(f"  {side} point foot, stance pivot about {', '.join(c['pivot'])}")
        print(f"    [{c['source']}]")
    if doc["contacts"] is None and "contacts" in src:
        print(f"  contacts: {src['contacts']}")
    if doc["mirror"]:
        print(f"  mirror map   [{src.get('mirror', 'given')}]")
        for pair in doc["mirror"]["pairs"]:
            print(f"    {pair['joint']} <-> {pair['mirror']}  sign {pair['sign']:+g}")
    else:
        print(f"  mirror map: none ({src.get('mirror', '-')})")
    if doc["ladder"]:
        print(f"  DOF ladder   [{src.get('ladder', 'given')}]")
        for st in doc["ladder"]:
            pivot = f"; pivot {', '.join(st['pivot'])}" if st["pivot"] else ""
            print(
                f"    {st['dofs']:3d} DOF {st['name']}: + {', '.join(st['joints']) or '-'}{pivot}"
            )
    for note in doc["notes"]:
        print(f"  note: {note}")
    if args.frames:
        print(f"  frames: {', '.join(doc['frames'])}")
    return EXIT_OK


def cmd_init(args: argparse.Namespace) -> int:
    path = Path(args.output)
    if path.suffix != ".toml":
        raise OutputError(f"{path}: a robot spec file ends in .toml")
    claim_output(path, "toml", force=args.force)
    args.model = args.robot_name
    robot = robot_from_args(args)
    text = robot.spec.to_toml()
    with atomic(path) as tmp:
        tmp.write_text(text, encoding="utf-8")
    print(f"wrote {path}: the spec of {robot.name} (edit it, then --robot {path})")
    return EXIT_OK


def cmd_list(args: argparse.Namespace) -> int:
    from rotto_dyn.model import MODELS
    from rotto_dyn.sources import erd_names

    doc = {"bundled": list(MODELS), "example-robot-data": erd_names()}
    if args.json:
        print(json.dumps(doc, indent=2))
        return EXIT_OK
    print("bundled: " + ", ".join(doc["bundled"]))
    print("example-robot-data (URDF robots): " + ", ".join(doc["example-robot-data"]))
    print("or a URDF file, or a spec file (.toml): rotto robot init ROBOT -o spec.toml")
    return EXIT_OK


def add_commands(sub: argparse._SubParsersAction) -> None:
    robot = sub.add_parser(
        "robot",
        help="what rotto makes of a robot: feet, soles, mirror map, DOF ladder",
        description="Load a robot (bundled, example-robot-data, a URDF or a spec file) and say "
        "what was found and inferred, and how; write its spec to edit.",
    )
    rsub = robot.add_subparsers(dest="robot_command", required=True, metavar="COMMAND")
    show = rsub.add_parser(
        "show",
        help="print the robot's description and how each part was found",
        description="The robot's joints (Pinocchio's order), feet, contacts (sole polygons or "
        "point feet and their pivots), mirror map (pairs and signs), DOF ladder, notes.",
    )
    show.add_argument("robot_name", metavar="ROBOT", help="the robot (see rotto robot list)")
    _robot_options(show)
    add_json(show)
    show.add_argument("--frames", action="store_true", help="also list the model's frames")
    show.set_defaults(func=cmd_show)
    init = rsub.add_parser(
        "init",
        help="write the robot's spec (TOML) for editing",
        description="Write the complete spec of a robot, what was inferred included, as a TOML "
        "file; edit it and pass it as --robot FILE.",
    )
    init.add_argument("robot_name", metavar="ROBOT", help="the robot (see rotto robot list)")
    _robot_options(init)
    add_output(init, "the spec file to write (.toml)", required=True)
    init.add_argument("--force", action="store_true", help="replace an existing spec file")
    init.set_defaults(func=cmd_init)
    lst = rsub.add_parser(
        "list",
        help="the robots rotto knows by name",
        description="The bundled models and the URDF robots of example-robot-data, by the "
        "names --robot takes.",
    )
    add_json(lst)
    lst.set_defaults(func=cmd_list)


def _robot_options(p: argparse.ArgumentParser) -> None:
    add_spec_options(p)
