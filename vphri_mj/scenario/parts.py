"""The body parts of a scenario: the ``[wall]`` table and the ``[[body]]`` tables (WallConfig,
BodyConfig), each an ISO/TS 15066 body region, clamped or transient, with its contact's spring and damping.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..core.errors import ConfigError
from ..core.outputs import safe_name
from ..human.iso import REGIONS
from .fields import CONTACT_MODELS, angles, choice, number, param, vector

#: How a body part is held (wall.mount, body.mount): "clamped", pinned against a rigid support (the
#: tissue spring-damper of Eq. 13 between the arm and a fixed surface: ISO/TS 15066's quasi-static
#: case, and what a force-measuring device with the region's spring rate reproduces); "transient", a
#: free mass m_H coupled to the arm by that tissue spring-damper, pushed away by the contact (the
#: standard's transient case and its two-body model).
MOUNTS = ("clamped", "transient")
#: What a body part is (wall.kind, body.kind): "body", a model of the human body region; "device", the
#: force/pressure measuring device of ISO/PAS 5672:2023 that stands in for it (clamped; the region's
#: spring rate K behind a damping pad: human.covers.device_pad_stiffness).
KINDS = ("body", "device")
#: The measuring device's damping pads [Shore A]: 10, 30 and 70 (GTE's CoboSafe-CBSF manual, "Damping
#: element K1": green 10 +/- 7, blue 30 +/- 5, red 70 +/- 5).
PAD_SHORE_A = (10.0, 30.0, 70.0)


#: The damping ratio of a free body part's end stop (WallConfig.reach_stop): critically damped on m_H, as the
#: hold's default (hold_damping_ratio = 1), a stated choice: a person's arm at the end of its range is stopped by
#: soft tissue and muscle, it does not bounce back off it elastically; no measured ratio is used here.
REACH_DAMPING_RATIO = 1.0


#: How far a body part's tissue stiffness may be from its region's Annex A value, either way [1]: a factor of
#: 100 admits every spring a study of tissue or padding has used here (the stiffness-damping sweep's 10-75 N/mm
#: on one region, a 4e6 N/m stiff-contact check: 53x), and refuses the unit slip of typing the standard's
#: N/mm figure into this N/m key (1000x too soft: the arm then sinks 88 mm into a hand "within the limits").
STIFFNESS_BAND = 100.0


#: The largest coordinate of a body part's position or half extent a scenario file may give [m]: no robot arm this
#: tool models reaches 10 m (the UR10e 1.3 m, the largest industrial arms about 4 m), and a position typed in mm, the
#: unit of a CAD drawing or a robot's pendant, is 1000x too large: [634, 0, 300] is 0.7 km from the base. Refused,
#: not warned (check_metres, for what a file or --set gives: the sweeps' shared free motion moves parts 1 km away).
MM_SUSPECT_M = 10.0


def check_metres(where: str, part: WallConfig) -> None:
    """Refuse a body part's pos or size (`where`: "wall", "body.<name>") with a coordinate over MM_SUSPECT_M: a
    ConfigError naming the key, the value, the unit and the value read as mm."""
    for key in ("pos", "size"):
        values = list(getattr(part, key))
        big = [v for v in values if abs(v) > MM_SUSPECT_M]
        if big:
            raise ConfigError(f"{where}.{key}: {values} has {big[0]:g} m, more than {MM_SUSPECT_M:g} m: the key is in "
                              f"metres (m), and a value in mm is 1000x too large ({values} mm = "
                              f"{[round(v / 1000, 6) for v in values]} m); allowed: at most {MM_SUSPECT_M:g} m each")


def _plausible_stiffness(key: str, value: float, body_region: str) -> None:
    k = REGIONS[body_region].stiffness_N_per_m
    if not k / STIFFNESS_BAND <= value <= k * STIFFNESS_BAND:
        raise ConfigError(f"{key}: {value:g} N/m is {max(value / k, k / value):.0f}x "
                          f"{'below' if value < k else 'above'} the {body_region}'s ISO/TS 15066 Annex A spring "
                          f"constant, {k:g} N/m ({k / 1000:g} N/mm); the key is in N/m (the standard lists N/mm: "
                          f"{value:g} N/mm would be {1000 * value:g} N/m); allowed: {k / STIFFNESS_BAND:g} to "
                          f"{k * STIFFNESS_BAND:g} N/m, within {STIFFNESS_BAND:g}x of the region's value")


@dataclass(frozen=True)
class WallConfig:
    """A body part: a box, its pose, its ISO/TS 15066 region, how it is held, and its tissue's contact law
    (Eq. 13 by default)."""

    pos: tuple[float, float, float] = param((0.0, -0.35, 0.25), unit="m", doc="centre in the world frame [m]")
    euler: tuple[float, float, float] = param((0.0, 0.0, 0.0), unit="rad", doc="xyz Euler angles [rad]")
    size: tuple[float, float, float] = param((0.4, 0.05, 0.25), unit="m", doc="half extents [m]")
    contact_model: str = param("eq13",
                               doc='"eq13": F = Ks x + D v at the contact points; "native": MuJoCo\'s soft contact')
    body_region: str = param("hand",
                             doc="ISO/TS 15066 region the wall stands for: its limits, and Ks unless stiffness is set")
    stiffness: float | None = param(None, unit="N/m",
                                    doc="Ks [N/m]; unset: the body region's effective spring constant")
    damping: float = param(0.0, unit="N s/m", doc="D [N s/m]")
    enabled: bool = param(True, doc="false: no wall at all (free motion)")
    mount: str = param("clamped", doc='"clamped": against a rigid support; "transient": a free mass m_H, pushed away')
    human_mass: float | None = param(None, unit="kg",
                                     doc="transient: m_H [kg]; unset: the body region's effective mass")
    hold_frequency: float = param(1.0, unit="Hz",
                                  doc="transient: natural frequency [Hz] of the weak spring holding the part in place")
    hold_damping_ratio: float = param(1.0, unit="1", doc="transient: damping ratio of that spring [1]")
    kind: str = param("body", doc='"body": the region\'s tissue; "device": an ISO/PAS 5672 measuring device (clamped)')
    pad_shore_a: float | None = param(None, doc="device: its damping pad's Shore A hardness, 10, 30 or 70")
    pad_thickness_mm: float | None = param(None, unit="mm", doc="device: the pad's thickness [mm] (the device's data)")
    pad_diameter_mm: float | None = param(None, unit="mm", doc="device: the pad's diameter [mm] (the device's data)")
    pad_damping: float = param(0.0, unit="N s/m", doc="device: the pad's damper, in parallel with its spring [N s/m]")
    moving_mass_kg: float | None = param(
        None, unit="kg", doc="device: the mass between pad and spring [kg] (the device's data; 0: none)")

    def __post_init__(self):
        where = self._where()
        object.__setattr__(self, "pos", vector(f"{where}.pos", self.pos, 3))
        object.__setattr__(self, "euler", angles(f"{where}.euler", self.euler, 3))
        object.__setattr__(self, "size", vector(f"{where}.size", self.size, 3, positive=True))
        choice(f"{where}.contact_model", self.contact_model, CONTACT_MODELS)
        choice(f"{where}.body_region", self.body_region, tuple(REGIONS))
        if self.stiffness is not None:
            object.__setattr__(self, "stiffness", number(f"{where}.stiffness", self.stiffness, lo=0.0, lo_open=True))
            _plausible_stiffness(f"{where}.stiffness", self.stiffness, self.body_region)
        object.__setattr__(self, "damping", number(f"{where}.damping", self.damping, lo=0.0))
        if not isinstance(self.enabled, bool):
            raise ConfigError(f"{where}.enabled: expected true or false, got {self.enabled!r}")
        choice(f"{where}.mount", self.mount, MOUNTS)
        if self.human_mass is not None:
            object.__setattr__(self, "human_mass", number(f"{where}.human_mass", self.human_mass, lo=0.0, lo_open=True,
                                                        hi=1000.0))
        object.__setattr__(self, "hold_frequency", number(f"{where}.hold_frequency", self.hold_frequency, lo=0.0,
                                                        lo_open=True, hi=100.0))
        object.__setattr__(self, "hold_damping_ratio", number(f"{where}.hold_damping_ratio", self.hold_damping_ratio,
                                                            lo=0.0, hi=100.0))
        self._check_device(where)

    def _check_device(self, where: str) -> None:
        choice(f"{where}.kind", self.kind, KINDS)
        pad = ("pad_shore_a", "pad_thickness_mm", "pad_diameter_mm", "moving_mass_kg")
        object.__setattr__(self, "pad_damping", number(f"{where}.pad_damping", self.pad_damping, lo=0.0))
        if self.kind != "device":
            given = [k for k in pad if getattr(self, k) is not None] + (["pad_damping"] if self.pad_damping else [])
            if given:
                raise ConfigError(f"{where}.{given[0]}: only for a measuring device (kind = \"device\"), got "
                                  f"{getattr(self, given[0])!r} with kind = {self.kind!r}")
            return
        if self.mount != "clamped" or self.contact_model != "eq13":
            key, value = ("mount", self.mount) if self.mount != "clamped" else ("contact_model", self.contact_model)
            raise ConfigError(f"{where}.{key}: a measuring device (kind = \"device\") is clamped and uses 'eq13' "
                              f"(its pad in series with its spring), got {value!r}")
        for key in pad:
            if getattr(self, key) is None:
                raise ConfigError(f"{where}.{key}: a measuring device needs it (its pad: Shore A 10, 30 or 70, "
                                  "thickness and diameter [mm]; the moving mass between pad and spring [kg], 0 "
                                  "for none; from the device's manual or data sheet)")
        shore = number(f"{where}.pad_shore_a", self.pad_shore_a)
        if shore not in PAD_SHORE_A:
            raise ConfigError(f"{where}.pad_shore_a: measuring devices carry pads of Shore A 10, 30 or 70, got "
                              f"{self.pad_shore_a!r}")
        object.__setattr__(self, "pad_shore_a", shore)
        for key, hi in (("pad_thickness_mm", 100.0), ("pad_diameter_mm", 500.0)):
            object.__setattr__(self, key, number(f"{where}.{key}", getattr(self, key), lo=0.0, lo_open=True, hi=hi))
        object.__setattr__(self, "moving_mass_kg", number(f"{where}.moving_mass_kg", self.moving_mass_kg, lo=0.0,
                                                        hi=50.0))

    @property
    def device(self) -> bool:
        """Whether the part is an ISO/PAS 5672 measuring device."""
        return self.kind == "device"

    @property
    def pad_area_cm2(self) -> float:
        """A device's pad area [cm^2], pi D^2 / 4."""
        return math.pi * (self.pad_diameter_mm / 10.0) ** 2 / 4.0

    def _where(self) -> str:
        return "wall"

    @property
    def ks(self) -> float:
        """The wall's stiffness in use [N/m]: `stiffness`, or the body region's."""
        return self.stiffness if self.stiffness is not None else REGIONS[self.body_region].stiffness_N_per_m

    @property
    def transient(self) -> bool:
        return self.mount == "transient"

    @property
    def m_h(self) -> float:
        """The body part's effective mass m_H in use [kg] (transient): `human_mass`, or the region's."""
        return self.human_mass if self.human_mass is not None else REGIONS[self.body_region].mass_kg

    @property
    def hold_gains(self) -> tuple[float, float]:
        """The holding spring of a transient part per slide joint: (stiffness [N/m], damping [N s/m]),
        k_h = m_H (2 pi f_h)^2 and c_h = 2 zeta m_H (2 pi f_h) (docs/standard-notes.md: a weak hold, far below
        the tissue's stiffness, so the part is the standard's free mass during the contact)."""
        w = 2.0 * math.pi * self.hold_frequency
        return self.m_h * w * w, 2.0 * self.hold_damping_ratio * self.m_h * w

    @property
    def reach_stop(self) -> tuple[float, float]:
        """The end stop that holds a transient part beyond its reach (``validity.part_travel_m`` from where it
        stood; sim/contact.py): (stiffness [N/m], damping [N s/m]), the region's ISO/TS 15066 Annex A spring
        constant k (the body presses back with its tissue, whatever spring the contact is configured with) and
        c = 2 REACH_DAMPING_RATIO sqrt(k m_H) (docs/standard-notes.md, "Beyond the paper: body parts that can move")."""
        k = REGIONS[self.body_region].stiffness_N_per_m
        return k, 2.0 * REACH_DAMPING_RATIO * math.sqrt(k * self.m_h)


#: The name the [wall] section's body part goes by (in the model, the recording and the summary).
WALL_NAME = "wall"


@dataclass(frozen=True)
class BodyConfig(WallConfig):
    """One more body part (a ``[[body]]`` table): the same keys as [wall], and a name."""

    name: str = param("", doc="letters, digits and -_. only: it names the part's model body, columns and summary entry")

    def __post_init__(self):
        if not isinstance(self.name, str) or not self.name:
            raise ConfigError(f"body.name: every [[body]] needs a name (e.g. name = \"hand\"), got {self.name!r}")
        safe_name(f"body[{self.name!r}].name", self.name)
        if self.name == WALL_NAME:
            raise ConfigError(f"body.name: {WALL_NAME!r} is the [wall] section's body part; give this one another "
                              "name")
        super().__post_init__()

    def _where(self) -> str:
        return f"body.{self.name}"

