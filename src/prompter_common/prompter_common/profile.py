"""Robot profiles: the robot's physical constraints as one validated YAML file.

Prompter's first idea is that the body (radius, camera pose, reach, how far to stand back
from a door) is explicit, swappable knowledge.  Every consumer (sim, map, controller) loads
the same file through :func:`load_profile`, which rejects an unknown key, a missing key, a
wrong type or an impossible value with a one-line error naming the file and the field.
"""
from __future__ import annotations

import math
import os
from pathlib import Path
from typing import List, Union

import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError, ValidationInfo, field_validator

# The interaction actions of ALFRED; a profile may mark any of them as deforming.
INTERACTION_ACTIONS = (
    "PickupObject", "PutObject", "OpenObject", "CloseObject",
    "ToggleObjectOn", "ToggleObjectOff", "SliceObject",
)


class ProfileError(ValueError):
    """A profile that cannot be used; the message is one line: ``FILE: field: problem``."""


class _Strict(BaseModel):
    # strict: a string "0.2" is not a radius; extra='forbid': a typo is not silently ignored;
    # allow_inf_nan=False: YAML's .inf would otherwise pass every "> 0" bound.
    model_config = ConfigDict(extra="forbid", strict=True, frozen=True, allow_inf_nan=False)


class Base(_Strict):
    radius: float = Field(gt=0, description="Radius of the circle that encloses the base footprint, m.")
    step: float = Field(gt=0, description="Distance of one MoveAhead, m.")
    rotation_deg: float = Field(gt=0, le=180, description="Angle of one RotateLeft/RotateRight, degrees.")


class Camera(_Strict):
    height: float = Field(gt=0, description="Height of the optical centre above the floor, m.")
    hfov_deg: float = Field(gt=0, lt=180, description="Horizontal field of view, degrees.")
    width: int = Field(gt=0, le=4096, description="Image width, pixels.")
    height_px: int = Field(gt=0, le=4096, description="Image height, pixels.")
    horizon_step_deg: float = Field(gt=0, le=90, description="Tilt change of one LookUp/LookDown, degrees.")
    horizon_min_deg: float = Field(ge=-90, le=90, description="Most upward tilt (negative looks up), degrees.")
    horizon_max_deg: float = Field(ge=-90, le=90, description="Most downward tilt (positive looks down), degrees.")

    # A field validator (not a model validator) so the error names camera.horizon_max_deg.
    @field_validator("horizon_max_deg")
    @classmethod
    def _range(cls, value: float, info: ValidationInfo) -> float:
        low = info.data.get("horizon_min_deg")
        if low is not None and low > value:
            raise ValueError(f"horizon_min_deg ({low}) is greater than horizon_max_deg ({value})")
        return value

    @property
    def vfov_deg(self) -> float:
        """Vertical field of view implied by the square pixels of a pinhole camera."""
        f = (self.width / 2) / math.tan(math.radians(self.hfov_deg) / 2)
        return math.degrees(2 * math.atan((self.height_px / 2) / f))


class Arm(_Strict):
    reach: float = Field(gt=0, description="Farthest interaction distance from the base centre, m.")


class Interaction(_Strict):
    deform_offset: float = Field(ge=0, description="Distance to stand back for deforming actions, m.")
    deforming_actions: List[str] = Field(description="Actions that move part of the target (a door).")

    @field_validator("deforming_actions")
    @classmethod
    def _known(cls, value: List[str]) -> List[str]:
        unknown = [a for a in value if a not in INTERACTION_ACTIONS]
        if unknown:
            raise ValueError(f"unknown action {unknown[0]!r}; known: {', '.join(INTERACTION_ACTIONS)}")
        return value


class RobotProfile(_Strict):
    name: str = Field(min_length=1)
    base: Base
    camera: Camera
    arm: Arm
    interaction: Interaction
    source: str = Field(default="", exclude=True, description="The file this profile was read from.")


def profiles_dir() -> Path:
    """Where named profiles live: $PROMPTER_PROFILES_DIR, the source tree, the package's share dir
    in the ament index (a colcon install), or this Python's environment's share dir."""
    env = os.environ.get("PROMPTER_PROFILES_DIR")
    if env:
        return Path(env)
    here = Path(__file__).resolve()
    for parent in here.parents:  # running from a checkout: <root>/src/prompter_common/prompter_common
        if (parent / "robot_profiles").is_dir():
            return parent / "robot_profiles"
    from .share import installed
    return installed("robot_profiles")


def resolve_profile(name_or_path: Union[str, Path]) -> Path:
    """A path to a YAML file, or the name of a shipped profile (``alfred_agent``)."""
    p = Path(name_or_path)
    if p.suffix in (".yaml", ".yml") or p.exists():
        return p
    candidate = profiles_dir() / f"{name_or_path}.yaml"
    if not candidate.exists():
        known = sorted(x.stem for x in profiles_dir().glob("*.yaml"))
        raise ProfileError(f"{name_or_path}: no such robot profile; known: {', '.join(known) or 'none'}")
    return candidate


def _field_path(loc) -> str:
    return ".".join(str(x) for x in loc if not str(x).startswith("function-after"))


def load_profile(name_or_path: Union[str, Path]) -> RobotProfile:
    """Load and validate a profile; raises :class:`ProfileError` with ``FILE: field: problem``."""
    path = resolve_profile(name_or_path)
    try:
        text = path.read_text()
    except OSError as e:
        raise ProfileError(f"{path}: cannot read: {e.strerror}") from None
    except UnicodeDecodeError:
        raise ProfileError(f"{path}: not a text file (a profile is YAML)") from None
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as e:
        mark = getattr(e, "problem_mark", None)
        where = f" at line {mark.line + 1}" if mark else ""
        problem = " ".join(str(getattr(e, "problem", None) or e).split())  # a ReaderError spans lines
        raise ProfileError(f"{path}: malformed YAML{where}: {problem}") from None
    if not isinstance(data, dict):
        raise ProfileError(f"{path}: expected a mapping of keys, got {type(data).__name__}")
    # YAML reads "1" as int; a float field must still accept it, so widen ints to floats only there.
    try:
        profile = RobotProfile.model_validate(_widen_ints(data, RobotProfile))
    except ValidationError as e:
        err = e.errors()[0]
        field = _field_path(err["loc"])
        msg = err["msg"].removeprefix("Value error, ")
        if err["type"] == "missing":
            msg = "missing required key"
        elif err["type"] == "extra_forbidden":
            msg = "unknown key"
        elif "input" in err and err["type"] not in ("value_error",):
            msg = f"{msg} (got {err['input']!r})"
        raise ProfileError(f"{path}: {field or '<top>'}: {msg}") from None
    return profile.model_copy(update={"source": str(path)})


def _widen_ints(data, model):
    if not isinstance(data, dict):
        return data
    out = {}
    for key, value in data.items():
        field = model.model_fields.get(key)
        if field is None:
            out[key] = value
        elif isinstance(field.annotation, type) and issubclass(field.annotation, BaseModel):
            out[key] = _widen_ints(value, field.annotation)
        elif field.annotation is float and type(value) is int:
            out[key] = float(value)
        else:
            out[key] = value
    return out
