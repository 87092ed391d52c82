"""Docker cannot run here: check statically that docker/Dockerfile and docker/compose.yaml refer to
things that exist -- every COPY source in the build context, every `ros2 run <package> <executable>`
of compose in a workspace package that declares that executable."""
from __future__ import annotations

import ast
import glob
import re
import shlex
from pathlib import Path

import pytest
import yaml

ROOT = Path(__file__).resolve().parents[1]
DOCKERFILE = ROOT / "docker" / "Dockerfile"
COMPOSE = ROOT / "docker" / "compose.yaml"
SRC = ROOT / "ros2_ws" / "src"


def dockerfile_instructions(text: str):
    """(INSTRUCTION, arguments) with line continuations joined and comments dropped."""
    lines, cur = [], ""
    for raw in text.splitlines():
        s = raw.strip()
        if not cur and (not s or s.startswith("#")):
            continue
        if s.endswith("\\"):
            cur += s[:-1] + " "
            continue
        cur += s
        lines.append(cur)
        cur = ""
    out = []
    for line in lines:
        word, _, rest = line.partition(" ")
        out.append((word.upper(), rest.strip()))
    return out


def copy_sources(args: str):
    if args.startswith("["):
        parts = ast.literal_eval(args)
    else:
        parts = shlex.split(args)
    parts = [p for p in parts if not p.startswith("--")]
    return parts[:-1]


def compose():
    return yaml.safe_load(COMPOSE.read_text())


def build_context() -> Path:
    contexts = {(COMPOSE.parent / s["build"]["context"]).resolve()
                for s in compose()["services"].values() if "build" in s}
    assert len(contexts) == 1, f"expected one build context, got {contexts}"
    return contexts.pop()


def packages() -> dict:
    """Workspace packages: name -> directory."""
    out = {}
    for xml in SRC.glob("*/package.xml"):
        m = re.search(r"<name>\s*([^<\s]+)\s*</name>", xml.read_text())
        out[m.group(1)] = xml.parent
    return out


def console_scripts(pkg_dir: Path) -> dict:
    """name -> 'module:function' from setup.py's console_scripts."""
    text = (pkg_dir / "setup.py").read_text() if (pkg_dir / "setup.py").exists() else ""
    return {m.group(1): m.group(2) for m in re.finditer(r'"([\w.-]+)\s*=\s*([\w.]+:[\w.]+)"', text)}


def compose_commands():
    for name, svc in compose()["services"].items():
        cmd = svc.get("command")
        if cmd is None:
            continue
        argv = shlex.split(cmd) if isinstance(cmd, str) else list(cmd)
        yield name, argv


def ros2_run_commands():
    """The `ros2 run` commands (`ros2 launch` ones are checked by manipulator_sim/test/test_launch_file.py)."""
    for name, argv in compose_commands():
        if argv[:2] != ["ros2", "launch"]:
            yield name, argv


def test_files_exist():
    assert DOCKERFILE.is_file() and COMPOSE.is_file()


def test_dockerfile_from_ros_jazzy_and_entrypoint():
    ins = dockerfile_instructions(DOCKERFILE.read_text())
    assert ins[0][0] == "FROM" and ins[0][1].startswith("ros:jazzy")
    assert any(i == "ENTRYPOINT" for i, _ in ins)
    assert any(i == "RUN" and "colcon build" in a for i, a in ins)


def test_every_copy_source_exists_in_the_build_context():
    ctx = build_context()
    assert ctx == ROOT, "compose's build context should be the repository root"
    sources = []
    for ins, args in dockerfile_instructions(DOCKERFILE.read_text()):
        if ins in ("COPY", "ADD"):
            if "--from=" in args:
                continue
            sources += copy_sources(args)
    assert sources, "the Dockerfile copies nothing"
    for s in sources:
        assert glob.glob(str(ctx / s)), f"COPY source '{s}' does not exist in {ctx}"


def test_compose_dockerfile_exists():
    for name, svc in compose()["services"].items():
        if "build" in svc:
            ctx = (COMPOSE.parent / svc["build"]["context"]).resolve()
            assert (ctx / svc["build"].get("dockerfile", "Dockerfile")).is_file(), name


def test_compose_runs_declared_executables():
    pkgs = packages()
    cmds = list(ros2_run_commands())
    assert {n for n, _ in cmds} >= {"plant", "controller"}
    for name, argv in compose_commands():
        assert argv[:2] in (["ros2", "run"], ["ros2", "launch"]), f"service {name}: expected 'ros2 run|launch ...', got {argv}"
    for name, argv in cmds:
        pkg, exe = argv[2], argv[3]
        assert pkg in pkgs, f"service {name}: package '{pkg}' not in ros2_ws/src"
        scripts = console_scripts(pkgs[pkg])
        assert exe in scripts, f"service {name}: '{exe}' is not a console script of {pkg} ({sorted(scripts)})"


def test_compose_entry_point_modules_exist():
    from manipulator_common.entry import EXECUTABLES

    pkgs = packages()
    for name, argv in ros2_run_commands():
        assert console_scripts(pkgs[argv[2]])[argv[3]] == f"manipulator_common.entry:{argv[3]}"
        module = EXECUTABLES[argv[3]]
        assert (pkgs[argv[2]] / (module.replace(".", "/") + ".py")).is_file(), f"{name}: {module}"


def test_plant_command_parameters_are_known():
    from manipulator_sim.plant_config import PLANT_PARAMETERS

    for name, argv in ros2_run_commands():
        if argv[2:4] != ["manipulator_sim", "plant"]:
            continue
        params = [argv[i + 1].split(":=")[0] for i, a in enumerate(argv) if a == "-p"]
        assert set(params) <= set(PLANT_PARAMETERS.names()), params
