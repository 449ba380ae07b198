"""The robot description: geometry, masses, servo mapping, joint limits and stance.

Frames: the trunk frame has x forward, y left, z up, origin at the trunk's centre. Each leg is
mounted at ``mount`` (trunk frame, metres) pointing along ``mount_yaw_deg`` (0 = +x, CCW
positive). A leg's joints are coxa (yaw about z), femur (pitch) and tibia (pitch), each at angle 0
when its link points straight out horizontally along the leg; femur and tibia angles are positive
upward (the foot rises). A servo maps ticks to its joint angle as

    angle = direction * (tick - 512 - offset) * (300 deg / 1023 ticks)

so ``offset`` absorbs the horn's mounting and ``direction`` (+1 / -1) mirrored mounting. That is
the AX-12A; in general ticks, offsets and limits are in the joint's servo model's units:

    angle = direction * (tick - center - offset) * (range / span)

(AX: centre 512, 300° over 1023 ticks; MX and X series: centre 2048, 360° over 4096 ticks). The
robot names its servo model once (``servo: xl430-w250``); a joint may override it (``model:``).
Every default below is the paper's robot: 18 AX-12A, about 2 kg, about 45 x 40 cm in stance.
"""

from __future__ import annotations

import contextlib
import math
from typing import Any, Literal

from pydantic import (
    BaseModel,
    ConfigDict,
    Field,
    PrivateAttr,
    field_validator,
    model_validator,
)

from hexa.servo.model import ServoModel
from hexa.servo.registry import DEFAULT_MODEL, servo_model
from hexa.servo.table import ControlTable

TICK_RAD = math.radians(300.0 / 1023.0)
"""Radians per tick of the AX-12A (the default model); other models: ``ServoModel.rad_per_tick``."""
CENTER_TICK = 512
TIBIA_OFFSET = 307  # ticks: 90 deg at 300/1023 deg per tick
MIN_LEGS, MAX_LEGS = 4, 8
_JOINTS = ("coxa", "femur", "tibia")
LEG_KINDS: dict[tuple[str, ...], str] = {
    ("coxa", "femur", "tibia"): "yaw-pitch-pitch",
    ("coxa", "femur"): "yaw-pitch",
    ("femur", "tibia"): "pitch-pitch",
}
"""The supported legs by the joints they have (docs/robots.md)."""


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class JointServo(_Model):
    """One joint's servo: bus id, model, ticks-to-angle mapping and allowed ticks (its units)."""

    id: int = Field(ge=0, le=253, description="Dynamixel id on the bus")
    model: str | None = Field(
        None, min_length=1, description="servo model of this joint; default: the robot's servo"
    )
    offset: int = Field(
        0, ge=-4095, le=4095, description="ticks added to the model's centre at joint angle 0"
    )
    direction: Literal[1, -1] = Field(1, description="+1 if ticks grow with the joint angle")
    min_tick: int = Field(0, ge=0, le=4095, description="lowest allowed set point")
    max_tick: int = Field(
        1023, ge=0, le=4095, description="highest allowed set point; default: the model's top"
    )
    _servo: ServoModel | None = PrivateAttr(None)
    _scale: tuple[int, float] | None = PrivateAttr(None)

    @field_validator("model")
    @classmethod
    def _known_model(cls, name: str | None) -> str | None:
        if name is not None:
            servo_model(name)
        return name

    @model_validator(mode="after")
    def _range(self) -> JointServo:
        if self.min_tick >= self.max_tick:
            raise ValueError(f"min_tick {self.min_tick} must be below max_tick {self.max_tick}")
        return self

    @property
    def servo_model(self) -> ServoModel:
        """The joint's servo model (resolved by the robot description; AX-12A standalone)."""
        private = self.__pydantic_private__  # (read directly: BaseModel.__getattr__ is slow)
        servo = private.get("_servo") if private is not None else None
        return servo if servo is not None else servo_model(self.model or DEFAULT_MODEL)

    def _centre_and_scale(self) -> tuple[int, float]:
        """The model's ``center_tick`` and ``rad_per_tick``, kept once the model is resolved
        (the gait converts every leg's angles at every tick)."""
        private = self.__pydantic_private__
        kept = private.get("_scale") if private is not None else None
        if kept is not None:
            return kept  # type: ignore[no-any-return]
        m = self.servo_model
        return m.center_tick, m.rad_per_tick

    def resolve(self, model: ServoModel) -> None:
        """Give the joint its model (the robot description does, validating itself)."""
        self._servo = model
        self._scale = (model.center_tick, model.rad_per_tick)

    def angle(self, tick: float) -> float:
        """Joint angle in radians for a position in ticks."""
        center, rad = self._centre_and_scale()
        return self.direction * (tick - center - self.offset) * rad

    def tick(self, angle: float) -> float:
        """Position in ticks (unrounded) for a joint angle in radians."""
        center, rad = self._centre_and_scale()
        return center + self.offset + self.direction * angle / rad


class LinkDescription(_Model):
    """Lengths (joint axis to joint axis, tibia to the foot tip) and masses of a leg's links."""

    coxa_length: float = Field(0.052, gt=0, le=0.5, description="coxa axis to femur axis [m]")
    femur_length: float = Field(0.066, gt=0, le=0.5, description="femur axis to tibia axis [m]")
    tibia_length: float = Field(0.133, gt=0, le=0.5, description="tibia axis to foot tip [m]")
    coxa_mass: float = Field(0.015, ge=0, description="coxa bracket, without servos [kg]")
    femur_mass: float = Field(0.020, ge=0, description="femur brackets, without servos [kg]")
    tibia_mass: float = Field(0.030, ge=0, description="tibia link and foot [kg]")
    foot_radius: float = Field(0.008, gt=0, le=0.05, description="foot tip sphere radius [m]")
    foot_friction: float = Field(0.9, gt=0, le=3, description="sliding friction, rubber on wood")


class LegDescription(_Model):
    """One leg: where it is mounted, which servos drive it and (optionally) its own links."""

    name: str = Field(pattern=r"^[a-z][a-z0-9_]*$")
    mount: tuple[float, float, float] = Field(description="mount point in the trunk frame [m]")
    mount_yaw_deg: float = Field(ge=-180, le=180, description="direction the leg points [deg]")
    coxa: JointServo | None = Field(None, description="yaw joint; none on a pitch–pitch leg")
    femur: JointServo
    tibia: JointServo | None = Field(None, description="knee joint; none on a yaw–pitch leg")
    links: LinkDescription | None = Field(
        None, description="this leg's link lengths and masses; default: the robot's links"
    )

    @model_validator(mode="after")
    def _supported_kind(self) -> LegDescription:
        if self.joint_names not in LEG_KINDS:
            kinds = "; ".join(f"{k}: {', '.join(j)}" for j, k in LEG_KINDS.items())
            raise ValueError(
                f"leg {self.name}: joints {', '.join(self.joint_names)} are not a supported leg "
                f"kind ({kinds})"
            )
        return self

    @property
    def joint_names(self) -> tuple[str, ...]:
        """The joints this leg has, from the mount out (coxa, femur, tibia or two of them)."""
        return tuple(j for j in _JOINTS if getattr(self, j) is not None)

    @property
    def kind(self) -> str:
        """``yaw-pitch-pitch``, ``yaw-pitch`` or ``pitch-pitch``."""
        return LEG_KINDS[self.joint_names]

    @property
    def servos(self) -> tuple[JointServo, ...]:
        """The servos of :attr:`joint_names`, in that order."""
        return tuple(s for s in (self.coxa, self.femur, self.tibia) if s is not None)

    def joint(self, name: str) -> JointServo:
        """The servo of joint ``name``; KeyError if the leg has none."""
        servo = getattr(self, name, None) if name in _JOINTS else None
        if servo is None:
            raise KeyError(f"leg {self.name} ({self.kind}) has no {name}")
        return servo  # type: ignore[no-any-return]


class TrunkDescription(_Model):
    size: tuple[float, float, float] = Field((0.26, 0.15, 0.04), description="box x, y, z [m]")
    mass: float = Field(0.60, gt=0, description="frame, board, battery; servos excluded [kg]")


class StanceDescription(_Model):
    """The default standing pose: each foot ``radius`` out from its mount along the leg,
    the trunk ``height`` above the ground (mount plane to foot tips)."""

    height: float = Field(0.09, gt=0, le=0.5, description="trunk mount plane above ground [m]")
    radius: float = Field(0.125, gt=0, le=0.6, description="foot distance from its mount [m]")


def _leg(
    name: str, x: float, y: float, yaw: float, first_id: int, side: int,
    model: ServoModel | None = None,
) -> LegDescription:
    # Mirrored mounting: the right side's femur and tibia servos turn the other way. The tibia
    # horn is mounted so that tick 512 has the tibia folded 90 deg down from the femur (offset
    # 307 ticks), leaving fold range on both sides of the stance (about -119 deg). Another
    # model gets the same angles in its own ticks.
    d: Literal[1, -1] = 1 if side > 0 else -1

    def t(ax_ticks: int) -> int:
        if model is None:
            return ax_ticks
        return round(ax_ticks * (300.0 / 1023.0) / model.deg_per_tick)

    def at(ax_tick: int) -> int:
        return ax_tick if model is None else model.center_tick + t(ax_tick - CENTER_TICK)

    return LegDescription(
        name=name,
        mount=(x, y, 0.0),
        mount_yaw_deg=yaw,
        coxa=JointServo(id=first_id, min_tick=at(200), max_tick=at(824)),
        femur=JointServo(id=first_id + 1, direction=d, min_tick=at(100), max_tick=at(923)),
        tibia=JointServo(
            id=first_id + 2, offset=d * t(TIBIA_OFFSET), direction=d, min_tick=at(100),
            max_tick=at(923),
        ),
    )


def default_legs(model: ServoModel | None = None) -> tuple[LegDescription, ...]:
    """The paper's hexapod: left legs ids 1-9, right legs 10-18, front to rear (ticks of
    ``model``, by default the AX-12A)."""
    return (
        _leg("lf", 0.12, 0.065, 40.0, 1, +1, model),
        _leg("lm", 0.0, 0.075, 90.0, 4, +1, model),
        _leg("lr", -0.12, 0.065, 140.0, 7, +1, model),
        _leg("rf", 0.12, -0.065, -40.0, 10, -1, model),
        _leg("rm", 0.0, -0.075, -90.0, 13, -1, model),
        _leg("rr", -0.12, -0.065, -140.0, 16, -1, model),
    )


def _joint_defaults(joint: Any, robot_servo: str) -> Any:
    """A joint (dict or :class:`JointServo`) with its model's top tick where none is given;
    a fresh object either way, so that resolving its model never touches a shared one."""
    if isinstance(joint, JointServo):
        given, name = joint.model_fields_set, joint.model or robot_servo
    elif isinstance(joint, dict):
        given, name = set(joint), joint.get("model") or robot_servo
    else:
        return joint
    update: dict[str, Any] = {}
    if "max_tick" not in given:
        with contextlib.suppress(ValueError):  # the joint's own validation names it
            update["max_tick"] = servo_model(str(name)).max_tick
    if isinstance(joint, JointServo):
        return joint.model_copy(update=update)
    return {**joint, **update}


def _leg_defaults(leg: Any, robot_servo: str) -> Any:
    if isinstance(leg, LegDescription):
        return leg.model_copy(
            update={j: _joint_defaults(getattr(leg, j), robot_servo) for j in leg.joint_names})
    if isinstance(leg, dict):
        return {k: _joint_defaults(v, robot_servo) if k in _JOINTS else v
                for k, v in leg.items()}
    return leg


_SHARED = ("GOAL_POSITION", "PRESENT_POSITION", "TORQUE_ENABLE")
"""Registers every servo of one bus must hold at the same address and size: one SYNC WRITE
sets all goals, the control loop reads every position alike."""


def _check_layout(model: ServoModel, robot_model: ServoModel, where: str) -> None:
    if model is robot_model:
        return
    for name in _SHARED:
        ours, theirs = model.table.get(name), robot_model.table[name]
        if ours is None or (ours.address, ours.size) != (theirs.address, theirs.size):
            raise ValueError(
                f"{where}: the {model.title} keeps {name} elsewhere than the robot's "
                f"{robot_model.title}; servos of one robot must share the control-table "
                "layout (e.g. AX and MX on 1.0 firmware, or X series and MX on 2.0)"
            )


class RobotDescription(_Model):
    """Everything the twin, the kinematics and the gaits need to know about the robot."""

    name: str = "ax12-hexapod"
    servo: str = Field(
        DEFAULT_MODEL, min_length=1,
        description="servo model of every joint (hexa plugins: servo_model); a joint's "
        "model overrides it",
    )
    servo_mass: float = Field(
        0.0546, gt=0, description="mass of one servo [kg]; default: the servo model's"
    )
    trunk: TrunkDescription = TrunkDescription()
    links: LinkDescription = LinkDescription()
    legs: tuple[LegDescription, ...] = Field(
        default_factory=default_legs, min_length=MIN_LEGS, max_length=MAX_LEGS,
        description=f"the legs ({MIN_LEGS} to {MAX_LEGS})",
    )
    stance: StanceDescription = StanceDescription()

    @model_validator(mode="before")
    @classmethod
    def _model_defaults(cls, data: Any) -> Any:
        """Defaults that depend on the servo model: its mass, its top tick, the default legs
        in its ticks."""
        if not isinstance(data, dict):
            return data
        name = str(data.get("servo", DEFAULT_MODEL))
        try:
            model = servo_model(name)
        except ValueError:
            return data  # the ``servo`` field's validation names it
        data = dict(data)
        data.setdefault("servo_mass", model.motor.mass)
        if "legs" not in data:
            data["legs"] = default_legs(None if model.name == DEFAULT_MODEL else model)
        elif isinstance(data["legs"], list | tuple):
            data["legs"] = [_leg_defaults(leg, name) for leg in data["legs"]]
        return data

    @field_validator("servo")
    @classmethod
    def _known_servo(cls, name: str) -> str:
        servo_model(name)
        return name

    @model_validator(mode="after")
    def _resolve_models(self) -> RobotDescription:
        """Give every joint its model; its ticks must lie within the model's range."""
        for leg in self.legs:
            for joint, servo in zip(leg.joint_names, leg.servos, strict=True):
                model = servo_model(servo.model or self.servo)
                for what in ("min_tick", "max_tick"):
                    value = getattr(servo, what)
                    if value > model.max_tick:
                        raise ValueError(
                            f"{leg.name}.{joint}.{what} {value} is beyond the {model.title}'s "
                            f"0..{model.max_tick} ticks"
                        )
                if abs(servo.offset) > model.max_tick // 2:
                    raise ValueError(
                        f"{leg.name}.{joint}.offset {servo.offset} is beyond half the "
                        f"{model.title}'s {model.max_tick + 1}-tick range"
                    )
                _check_layout(model, servo_model(self.servo), f"{leg.name}.{joint}")
                servo.resolve(model)
        return self

    @property
    def protocol(self) -> int:
        """The protocol the bus speaks to this robot: its servo model's (the first it lists)."""
        return servo_model(self.servo).protocols[0]

    @property
    def control_table(self) -> ControlTable:
        """The control table the bus names registers in: the robot servo model's."""
        return servo_model(self.servo).table

    def servo_models(self) -> dict[int, ServoModel]:
        """The servo model of every servo id."""
        return {s.id: s.servo_model for leg in self.legs for s in leg.servos}

    @model_validator(mode="after")
    def _unique(self) -> RobotDescription:
        names = [leg.name for leg in self.legs]
        for name in names:
            if names.count(name) > 1:
                raise ValueError(f"leg name {name!r} used twice")
        seen: dict[int, str] = {}
        for leg in self.legs:
            for joint, servo in zip(leg.joint_names, leg.servos, strict=True):
                where = f"{leg.name}.{joint}"
                if servo.id in seen:
                    raise ValueError(
                        f"servo id {servo.id} used by both {seen[servo.id]} and {where}"
                    )
                seen[servo.id] = where
        return self

    @property
    def servo_ids(self) -> list[int]:
        return [s.id for leg in self.legs for s in leg.servos]

    def leg_links(self, name: str) -> LinkDescription:
        """The links of leg ``name``: its own, else the robot's shared ``links``."""
        return self.leg(name).links or self.links

    def leg(self, name: str) -> LegDescription:
        for leg in self.legs:
            if leg.name == name:
                return leg
        raise KeyError(name)

    def locate(self, servo_id: int) -> tuple[str, str]:
        """(leg name, joint name) of a servo id — for messages that name the servo's leg."""
        for leg in self.legs:
            for joint, servo in zip(leg.joint_names, leg.servos, strict=True):
                if servo.id == servo_id:
                    return leg.name, joint
        raise KeyError(servo_id)

    @property
    def total_mass(self) -> float:
        total = self.trunk.mass
        for leg in self.legs:
            links = leg.links or self.links
            total += links.coxa_mass + links.femur_mass + links.tibia_mass
            total += len(leg.servos) * self.servo_mass
        return total
