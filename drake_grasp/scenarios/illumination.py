"""Illuminations: the same camera under other lights, for datasets that must not learn one light.

Pose-class's paper trains under several illuminations and tests under others; so do its database here: five
training lights and three different test lights, varying direction (overhead, from either side, from the
camera, low and raking), intensity (0.45-1.3) and colour temperature (about 3200 K warm to 6500 K cool, as RGB
tints). :func:`with_illuminations` adds, for each, a copy ``<camera>@<illumination>`` of a scenario's camera with
its own ``RenderEngineVtk`` and lights, so one station renders a view under any of them (``Station.render``).

A user's own test lights (``--test-lights FILE``: a light's name to a list of Drake ``LightParameter``s in
Drake's YAML fields) replace the three test lights: :func:`read_light_set` checks the file and gives each light as
its YAML text, which travels with a trial's spec to any worker (:func:`lights_of` reads it back).
"""

from __future__ import annotations

import copy
from pathlib import Path

import yaml
from pydrake.common.yaml import yaml_load_typed
from pydrake.geometry import LightParameter, RenderEngineVtkParams, Rgba

from drake_grasp.errors import UserError, read_yaml
from drake_grasp.scenarios.scenario import Scenario

# Colour temperatures as light tints (normalised to the brightest channel).
NEUTRAL = Rgba(1.0, 1.0, 1.0, 1.0)  # about 5500 K
WARM = Rgba(1.0, 0.82, 0.62, 1.0)  # about 3200 K, tungsten
SUNSET = Rgba(1.0, 0.74, 0.5, 1.0)  # about 2700 K
COOL = Rgba(0.84, 0.91, 1.0, 1.0)  # about 6500 K, overcast daylight


def _light(frame: str, intensity: float, direction: tuple[float, float, float], color: Rgba = NEUTRAL
           ) -> LightParameter:
    return LightParameter(type="directional", frame=frame, intensity=intensity, direction=list(direction),
                          color=color)


TRAINING: dict[str, list[LightParameter]] = {
    "overhead": [_light("world", 1.0, (0.0, 0.0, -1.0))],
    "left_warm": [_light("world", 0.9, (0.6, -0.8, -0.7), WARM), _light("camera", 0.2, (0.0, 0.0, 1.0))],
    "right_cool": [_light("world", 1.0, (-0.7, -0.5, -0.6), COOL), _light("camera", 0.2, (0.0, 0.0, 1.0))],
    "camera_dim": [_light("camera", 0.5, (0.0, 0.0, 1.0))],
    "front_bright": [_light("camera", 1.1, (0.1, 0.1, 1.0)), _light("world", 0.3, (0.0, 0.0, -1.0))],
}
TEST: dict[str, list[LightParameter]] = {
    "sunset_raking": [_light("world", 0.8, (0.3, 1.0, -0.35), SUNSET), _light("camera", 0.15, (0.0, 0.0, 1.0))],
    "overhead_dim_cool": [_light("world", 0.55, (0.1, 0.2, -1.0), COOL)],
    "mixed": [_light("camera", 0.6, (0.0, -0.2, 1.0)), _light("world", 0.6, (-0.8, 0.5, -0.6), WARM)],
}
ILLUMINATIONS = {**TRAINING, **TEST}


def illuminated(camera: str, illumination: str) -> str:
    """The name of ``camera``'s copy under ``illumination``."""
    return f"{camera}@{illumination}"


LIGHT_TYPES = ("directional", "point", "spot")
LIGHT_FRAMES = ("world", "camera")


def _parse_lights(text: str, where: str) -> list[LightParameter]:
    try:
        lights = yaml_load_typed(schema=RenderEngineVtkParams, data=yaml.safe_dump({"lights": yaml.safe_load(text)}),
                                 allow_schema_with_no_yaml=True).lights
    except (RuntimeError, yaml.YAMLError) as error:
        raise UserError(f"{where}: {str(error).splitlines()[0]}") from None
    for k, light in enumerate(lights):
        if light.type not in LIGHT_TYPES:
            raise UserError(f"{where}[{k}]: field 'type' must be one of {', '.join(LIGHT_TYPES)} (got '{light.type}')")
        if light.frame not in LIGHT_FRAMES:
            raise UserError(f"{where}[{k}]: field 'frame' must be one of {', '.join(LIGHT_FRAMES)} "
                            f"(got '{light.frame}')")
        if not light.intensity >= 0.0:
            raise UserError(f"{where}[{k}]: field 'intensity' must be 0 or more (got {light.intensity})")
    return lights


def read_light_set(path: str | Path) -> dict[str, str]:
    """A user's test lights: FILE maps each light's name to a list of Drake ``LightParameter``s (``type``
    directional, point or spot; ``frame`` world or camera; ``intensity``, ``direction``, ``position``,
    ``attenuation_values``, ``cone_angle``, ``color: {rgba: [r, g, b, a]}``). Each name -> its lights' YAML text,
    checked; errors name the file and the light."""
    data = read_yaml(path, "the light set")
    if not isinstance(data, dict) or not data:
        raise UserError(f"{path}: a light set maps each light's name to a list of LightParameters")
    lights = {}
    for name, parameters in data.items():
        if not isinstance(name, str) or not name or not name.replace("_", "").replace("-", "").isalnum():
            raise UserError(f"{path}: light name {name!r} must be letters, digits, '-' and '_'")
        if name in TRAINING:
            raise UserError(f"{path}: light '{name}' is a training light's name: test lights need their own")
        if not isinstance(parameters, list) or not parameters:
            raise UserError(f"{path}: light '{name}' must be a non-empty list of LightParameters")
        text = yaml.safe_dump(parameters, sort_keys=True)
        _parse_lights(text, f"{path}: light '{name}'")
        lights[name] = text
    return lights


def lights_of(name: str, lights: str = "") -> list[LightParameter]:
    """The LightParameters of illumination ``name``: a shipped one's, or those of ``lights`` (the YAML text
    :func:`read_light_set` gave) when given."""
    if lights:
        return _parse_lights(lights, f"light '{name}'")
    if name not in ILLUMINATIONS:
        raise UserError(f"unknown illumination '{name}' (known: {', '.join(ILLUMINATIONS)})")
    return ILLUMINATIONS[name]


def under_illumination(scenario: Scenario, camera: str, name: str, lights: str = "") -> Scenario:
    """``scenario`` with ``camera``'s renderer lit by illumination ``name`` (a shipped one, or the user's
    ``lights`` as :func:`read_light_set` gave them); its depth and labels unchanged."""
    if camera not in scenario.cameras:
        raise UserError(f"no camera '{camera}' to illuminate (cameras: {', '.join(scenario.cameras) or 'none'})")
    config = copy.deepcopy(scenario.cameras[camera])
    config.renderer_name = f"vtk_{name}"
    config.renderer_class = RenderEngineVtkParams(lights=lights_of(name, lights))
    scenario.cameras = {**scenario.cameras, camera: config}
    return scenario


def with_illuminations(scenario: Scenario, camera: str, names: list[str] | None = None) -> Scenario:
    """``scenario`` with a copy of ``camera`` under each illumination of ``names`` (default: all), each with its
    own renderer; colour only (depth and labels from the original camera)."""
    if camera not in scenario.cameras:
        raise UserError(f"no camera '{camera}' to illuminate (cameras: {', '.join(scenario.cameras) or 'none'})")
    unknown = [n for n in names or [] if n not in ILLUMINATIONS]
    if unknown:
        raise UserError(f"unknown illumination '{unknown[0]}' (known: {', '.join(ILLUMINATIONS)})")
    cameras = dict(scenario.cameras)
    for name in names or list(ILLUMINATIONS):
        config = copy.deepcopy(scenario.cameras[camera])
        config.renderer_name = f"vtk_{name}"
        config.renderer_class = RenderEngineVtkParams(lights=ILLUMINATIONS[name])
        config.depth = config.label = False
        config.rgb = True
        cameras[illuminated(camera, name)] = config
    scenario.cameras = cameras
    return scenario
