"""The docs follow the code: the README's parameter tables are the nodes' own tables, its topic table
lists every topic of manipulator_sim.topics, and the commands it shows name executables that exist.
"""
import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text()


def test_parameter_tables_are_generated_from_the_code():
    p = subprocess.run([sys.executable, str(ROOT / "tools" / "docs_tables"), "--check"], capture_output=True, text=True)
    assert p.returncode == 0, p.stderr


def test_every_parameter_of_every_node_is_in_the_readme():
    sys.path.insert(0, str(ROOT / "tools"))
    import importlib.machinery
    import importlib.util

    loader = importlib.machinery.SourceFileLoader("docs_tables", str(ROOT / "tools" / "docs_tables"))
    spec = importlib.util.spec_from_loader("docs_tables", loader)
    mod = importlib.util.module_from_spec(spec)
    loader.exec_module(mod)
    for node, table in mod.tables().items():
        assert f"<!-- BEGIN generated: parameters {node} -->" in README, node
        for name in table.names():
            assert f"| `{name}` |" in README, f"{node}: parameter {name} missing from the README"


def test_every_topic_is_in_the_topic_table():
    from manipulator_sim import topics

    table = README[README.index("| topic | type |"):README.index("The names live in `manipulator_sim.topics`")]
    for topic, type_name in topics.TYPES.items():
        if topic == topics.EPISODE_METRICS:
            continue  # headless recordings only (docs/recording.md)
        short = type_name.replace("/msg/", "/")
        assert f"| `{topic}` | `{short}` |" in table, f"{topic} ({short}) missing from the README's topic table"


def test_ros2_run_commands_in_the_readme_exist():
    from ament_index_python.packages import get_package_prefix

    for pkg, exe in set(re.findall(r"ros2 run (\w+) (\w+)", README)):
        prefix = get_package_prefix(pkg)
        assert (Path(prefix) / "lib" / pkg / exe).is_file(), f"ros2 run {pkg} {exe}: no such executable"
