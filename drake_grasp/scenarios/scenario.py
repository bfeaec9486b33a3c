"""Typed scenario files (no postponed annotations here: Drake's YAML reader needs real types).

A scenario is YAML in Drake's conventions (as in ``manipulation``): ``directives`` (Drake model
directives), ``cameras`` (name -> ``CameraConfig``), ``plant_config`` (``MultibodyPlantConfig``), plus this
project's own ``robots`` (joint-level PD drivers of each robot and gripper) and ``holds`` (an object held
at a fixture's frame by a weld constraint that can be released). Only ``directives`` and ``cameras`` are
needed: a user can drop their own SDF object in front of a camera.

``add_model.file`` may be ``package://drake_grasp/...``, an absolute path, or a path relative to the
scenario file; :func:`load_scenario` resolves it and checks that it exists.
"""


import dataclasses as dc
import re
import typing
from pathlib import Path
from typing import Any, Iterator

import yaml
from pydrake.common.schema import Transform
from pydrake.common.yaml import yaml_load_typed
from pydrake.multibody.parsing import AddModel, ModelDirective, PackageMap
from pydrake.multibody.plant import MultibodyPlantConfig
from pydrake.systems.sensors import CameraConfig

from drake_grasp.control.drivers import RobotDriver
from drake_grasp.errors import UserError
from drake_grasp.paths import scenarios_dir, sdf_root


@dc.dataclass
class Hold:
    """``object_frame`` O (e.g. ``wrench::body``) welded at ``X_HO`` from ``holder_frame`` H (e.g.
    ``tripod::grip``) until released. The holder model's joints are locked where the scenario (or a trial)
    sets them; while held the object does not collide with the holder (it is held through the weld), once
    released it does. ``yields_at`` (N): a holder that gives way (a person's hand) lets go when pushed harder
    than this; None: it holds whatever pushes it (a clamp)."""

    holder_frame: str = ""
    object_frame: str = ""
    X_HO: Transform = dc.field(default_factory=Transform)
    yields_at: float | None = None


def _default_plant_config() -> MultibodyPlantConfig:
    return MultibodyPlantConfig(
        time_step=0.001, discrete_contact_approximation="sap", contact_model="point"
    )


@dc.dataclass
class Scenario:
    directives: list[ModelDirective] = dc.field(default_factory=list)
    cameras: typing.Mapping[str, CameraConfig] = dc.field(default_factory=dict)
    plant_config: MultibodyPlantConfig = dc.field(default_factory=_default_plant_config)
    robots: dict[str, RobotDriver] = dc.field(default_factory=dict)
    holds: list[Hold] = dc.field(default_factory=list)
    # "ideal": rendered images and the cameras' true poses; "realistic": sensor noise and camera poses from the
    # robot's encoders (drake_grasp.perception.sensing). Grasp trials choose with --sensing (default realistic).
    sensing: str = "ideal"


def with_objects(scenario: Scenario, names: typing.Iterable[str]) -> Scenario:
    """``scenario`` with each shipped object of ``names`` added once (``package://drake_grasp/objects/<name>.sdf``,
    the model instance named as the object), replacing a directive of the scenario's that adds one of them."""
    names = list(names)
    scenario.directives = [d for d in scenario.directives if d.add_model is None or d.add_model.name not in names]
    scenario.directives += [ModelDirective(add_model=AddModel(name=name, file=f"package://drake_grasp/objects/{name}.sdf"))
                            for name in names]
    return scenario


def with_object_files(scenario: Scenario, files: typing.Sequence[str | Path]) -> tuple[Scenario, tuple[str, ...]]:
    """``scenario`` with a user's object model files added (SDFormat or URDF; the model instance named as the
    file's stem), and those names; one-line errors for a missing file or a name the scenario has."""
    taken = {d.add_model.name for d in scenario.directives if d.add_model is not None}
    names = []
    for file in files:
        path = Path(file).resolve()
        if not path.is_file():
            raise UserError(f"{file}: no such object file")
        if path.suffix.lower() not in (".sdf", ".urdf"):
            raise UserError(f"{file}: an object is an SDFormat (.sdf) or URDF (.urdf) file")
        name = path.stem
        if not re.fullmatch(r"[A-Za-z_][A-Za-z0-9_]*", name):
            raise UserError(f"{file}: its stem '{name}' names the object: use letters, digits and '_'")
        if name in taken or name in names:
            raise UserError(f"{file}: the scenario already has a model named '{name}': rename the file")
        names.append(name)
        scenario.directives.append(ModelDirective(add_model=AddModel(name=name, file=f"file://{path}")))
    return scenario, tuple(names)


def package_map() -> PackageMap:
    """Drake's package map with ``drake_grasp`` registered."""
    packages = PackageMap.MakeEmpty()
    packages.AddPackageXml(str(sdf_root() / "package.xml"))
    return packages


def shipped_scenarios() -> dict[str, Path]:
    """Name -> path of each scenario shipped with the package."""
    return {p.stem: p for p in sorted(scenarios_dir().glob("*.yaml"))}


def resolve_scenario_path(name_or_path: str | Path) -> Path:
    """A path, or the name of a shipped scenario."""
    path = Path(name_or_path)
    if path.is_file():
        return path
    shipped = shipped_scenarios()
    if str(name_or_path) in shipped:
        return shipped[str(name_or_path)]
    raise UserError(f"{name_or_path}: no such scenario file (shipped: {', '.join(shipped)})")


def load_scenario(source: str | Path, *, text: str | None = None) -> Scenario:
    """Load and validate a scenario from a file (or from ``text``, with ``source`` naming it).

    Raises :class:`UserError` naming the file and the key at fault.
    """
    path = Path(source) if text is None else None
    if path is not None:
        path = resolve_scenario_path(path)
        try:
            text = path.read_text()
        except OSError as e:
            raise UserError(f"{source}: cannot read scenario ({e.strerror})") from None
    name = str(path or source)
    raw = _parse_raw(name, text)
    if not isinstance(raw, dict):
        raise UserError(f"{name}: a scenario must be a YAML mapping (got {type(raw).__name__})")
    try:
        scenario = yaml_load_typed(schema=Scenario, data=text, defaults=Scenario())
    except (RuntimeError, ValueError, TypeError, AssertionError) as e:
        raise UserError(f"{name}: {_explain(str(e), raw)}") from None
    base = path.parent if path is not None else Path.cwd()
    _resolve_model_files(name, scenario, base)
    _check_robots(name, scenario)
    if scenario.sensing not in ("ideal", "realistic"):
        raise UserError(f"{name}: 'sensing' must be 'ideal' or 'realistic' (got '{scenario.sensing}')")
    return scenario


def _parse_raw(name: str, text: str) -> Any:
    class _Loader(yaml.SafeLoader):
        pass

    # Drake's tags (!Rpy, !FovDegrees, ...) parse as plain mappings here; only the shape is checked.
    _Loader.add_multi_constructor("!", lambda loader, suffix, node: _construct_untagged(loader, node))
    try:
        return yaml.load(text, Loader=_Loader)
    except yaml.YAMLError as e:
        mark = getattr(e, "problem_mark", None)
        where = f" (line {mark.line + 1}, column {mark.column + 1})" if mark else ""
        problem = getattr(e, "problem", None) or str(e).splitlines()[0]
        raise UserError(f"{name}: malformed YAML{where}: {problem}") from None


def _construct_untagged(loader: yaml.SafeLoader, node: yaml.Node) -> Any:
    if isinstance(node, yaml.MappingNode):
        return loader.construct_mapping(node, deep=True)
    if isinstance(node, yaml.SequenceNode):
        return loader.construct_sequence(node, deep=True)
    return loader.construct_scalar(node)


def _walk(node: Any, path: str = "") -> Iterator[tuple[str, Any, Any]]:
    """Yield (path, key, value) for every mapping entry and list item of a parsed YAML tree."""
    items = node.items() if isinstance(node, dict) else enumerate(node) if isinstance(node, list) else ()
    for key, value in items:
        here = f"{path}[{key}]" if isinstance(key, int) else (f"{path}.{key}" if path else str(key))
        yield here, key, value
        yield from _walk(value, here)


def _explain(message: str, raw: Any) -> str:
    """Turn a schema error from Drake's YAML reader into one line that names the key at fault."""
    unknown = re.search(r"fields \[(.*?)\] were unknown", message)
    if unknown:
        names = [n.strip(" '\"") for n in unknown.group(1).split(",")]
        paths = [p for p, key, _ in _walk(raw) if key in names]
        return f"unknown key '{paths[0] if paths else names[0]}'"
    bad_value = re.search(r"could not convert string to \w+: '(.*)'", message)
    if bad_value:
        paths = [p for p, _, value in _walk(raw) if str(value) == bad_value.group(1)]
        if paths:
            return f"bad value '{bad_value.group(1)}' for '{paths[0]}' (expected a number)"
    return message.splitlines()[0]


def _resolve_model_files(name: str, scenario: Scenario, base: Path) -> None:
    packages = package_map()
    for i, directive in enumerate(scenario.directives):
        add_model = directive.add_model
        if add_model is None:
            continue
        key = f"directives[{i}].add_model.file"
        uri = add_model.file
        if not uri:
            raise UserError(f"{name}: '{key}' is empty")
        if uri.startswith("package://"):
            package, _, rest = uri[len("package://"):].partition("/")
            if not packages.Contains(package):
                raise UserError(f"{name}: '{key}': unknown package '{package}' in {uri}")
            local = Path(packages.GetPath(package)) / rest
        elif uri.startswith("file://"):
            local = Path(uri[len("file://"):])
        else:
            local = Path(uri) if Path(uri).is_absolute() else (base / uri).resolve()
            add_model.file = f"file://{local}"
        if not local.is_file():
            raise UserError(f"{name}: '{key}': model file not found: {local}")


def _check_robots(name: str, scenario: Scenario) -> None:
    models = {d.add_model.name for d in scenario.directives if d.add_model is not None}
    for robot, driver in scenario.robots.items():
        if driver.model not in models:
            raise UserError(f"{name}: 'robots.{robot}.model': no model instance named '{driver.model}' in directives")
        for gripper, spec in driver.grippers.items():
            if len(spec.joints) != 2:
                raise UserError(f"{name}: 'robots.{robot}.grippers.{gripper}.joints' must name two finger joints")
        for arm, spec in driver.arms.items():
            if spec.gripper and spec.gripper not in driver.grippers:
                raise UserError(f"{name}: 'robots.{robot}.arms.{arm}.gripper': no gripper named '{spec.gripper}'")
