"""The layout's rule, read from the modules' own imports: the contract imports nothing of
the project above it, each role imports only the contract and itself, and the application
(``hil``) is the one place that knows every role.

The packages are found on disk (every top-level folder with an ``__init__.py`` but the
tests), so a new package is a role, held to the rule, without a list to keep up to date.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
CONTRACT = "contract"
APPLICATION = "hil"
PACKAGES = sorted(
    path.name
    for path in ROOT.iterdir()
    if (path / "__init__.py").is_file() and path.name not in ("tests", "examples")
)
ROLES = [name for name in PACKAGES if name not in (CONTRACT, APPLICATION)]


def module_name(path: Path, root: Path = ROOT) -> str:
    parts = path.relative_to(root).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def project_imports(path: Path, root: Path = ROOT) -> set[str]:
    """The project modules ``path`` imports, anywhere in it (functions included)."""
    name = module_name(path, root)
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    found = set()
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            targets = [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[: len(base) - node.level + 1]
                targets = [".".join([*base, *([node.module] if node.module else [])])]
            else:
                targets = [node.module or ""]
        else:
            continue
        found.update(t for t in targets if t.split(".")[0] in PACKAGES)
    return found


def modules_of(package: str) -> list[Path]:
    return sorted((ROOT / package).rglob("*.py"))


def test_the_packages_are_the_contract_the_roles_and_the_application():
    assert CONTRACT in PACKAGES and APPLICATION in PACKAGES
    assert {"controller", "drive_emulator", "plant", "dashboard", "recorder"} <= set(ROLES)


@pytest.mark.parametrize("path", modules_of(CONTRACT), ids=module_name)
def test_the_contract_imports_nothing_above_it(path):
    upward = {m for m in project_imports(path) if m.split(".")[0] != CONTRACT}
    assert not upward, f"{module_name(path)} imports {sorted(upward)}"


@pytest.mark.parametrize("path", [p for role in ROLES for p in modules_of(role)], ids=module_name)
def test_a_role_imports_only_the_contract_and_itself(path):
    role = module_name(path).split(".")[0]
    others = {m for m in project_imports(path) if m.split(".")[0] not in (CONTRACT, role)}
    assert not others, f"{module_name(path)} imports {sorted(others)}"


def test_the_rule_reads_every_kind_of_import(tmp_path):
    """The reader itself: absolute, from-, relative and function-level imports count."""
    package = tmp_path / "plant"
    package.mkdir()
    (package / "__init__.py").write_text("")
    module = package / "sample.py"
    module.write_text(
        "import controller.master\nfrom . import arm\nimport numpy\n"
        "def f():\n    from dashboard.view import DashboardView\n"
    )
    assert project_imports(module, tmp_path) == {"controller.master", "plant", "dashboard.view"}
