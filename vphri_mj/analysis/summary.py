"""A run's summary as frozen typed records: ``Summary``, its ``BodyPartSummary`` entries, their ``Episode``\\ s.

``analysis.summarize.summarize(result)`` computes the metrics of a finished run (``Result.summary_record``
computes them once and keeps them); ``Summary.to_dict()`` is summary.json, key for key and in the same order
(``Result.summary()``, the dict that code written for the untyped summary reads). Each quantity's unit is its
field's metadata, ``unit(Summary, "peak_contact_force_N")`` == "N" ("1": a ratio or a count; None: a name, a
flag or words), so that a reader takes it from the type rather than from the key's suffix.

A key that some runs do not have (a run without contact has no impact model, a part that is not a measuring
device no device keys, a run judged on force alone no pressure keys, a Result without provenance no
simulated_to_s) is ``ABSENT`` in the record and left out of ``to_dict()``, which keeps it apart from a key
that is there with the value None (JSON null: e.g. the damped impact model's duration of an overdamped
contact). ``record.get(name)`` reads either as None, as ``dict.get`` did.

Adding a key to the summary: its field here, where its position is its place in summary.json, and its value
in ``analysis.summarize.metrics`` (the computation); ``from_dict`` refuses a computed key without a field, so
neither can be forgotten. The JSON side (to_dict, from_dict, ABSENT, metric) is analysis.record.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

from .record import ABSENT, Record, metric, unit

__all__ = ["ABSENT", "SUMMARY_KEYS", "BodyPartSummary", "CoverSummary", "Episode", "GoverningEpisode", "Summary",
           "unit"]


_RECORD = dict(frozen=True, kw_only=True, slots=True)


@dataclass(**_RECORD)
class GoverningEpisode(Record):
    """The contact episode that governs the run's verdict: the body part's name and the episode's index."""

    body_part: str = metric()
    index: int = metric()


@dataclass(**_RECORD)
class CoverSummary(Record):
    """A soft cover on links of the arm (human.covers; the scenario's [[covers]])."""

    links: tuple[str, ...] = metric()
    thickness_mm: float = metric("mm")
    shore_a: float | None = metric("Shore A")
    material: str | None = metric()
    spring_rate_N_per_mm: float = metric("N/mm")
    damping_N_s_per_m: float = metric("N s/m")
    travel_mm: float = metric("mm")


@dataclass(**_RECORD)
class Episode(Record):
    """A contact episode of a body part and the ISO/TS 15066 limit it is judged by (human.episodes)."""

    start_s: float = metric("s")
    end_s: float = metric("s")
    duration_s: float = metric("s")
    transient_peak_N: float = metric("N")
    transient_peak_time_s: float = metric("s")
    transient_limit_N: float = metric("N")
    contact_permitted: bool = metric()
    reason: str = metric(optional=True)  # a free skull or face: why no contact is permitted
    kind: str = metric()  # "transient" or "quasi-static"
    peak_force_N: float = metric("N")
    peak_time_s: float = metric("s")
    limit_N: float = metric("N")
    transient_within: bool | None = metric()
    transient_peak_pressure_N_per_cm2: float = metric("N/cm^2", optional=True)
    transient_pressure_limit_N_per_cm2: float = metric("N/cm^2", optional=True)
    peak_pressure_N_per_cm2: float = metric("N/cm^2", optional=True)
    pressure_limit_N_per_cm2: float = metric("N/cm^2", optional=True)
    within: bool | None = metric()
    ratio: float = metric("1")
    #: Each limit's ratio ("force transient", "pressure quasi-static", ...), as (limit, ratio) pairs.
    ratios: tuple[tuple[str, float], ...] = metric("1", mapping=True)
    governing_limit: str | None = metric()

    def ratio_of(self, limit: str) -> float | None:
        """The episode's ratio to `limit` ("force transient", ...), None where it was not judged by it."""
        return dict(self.ratios).get(limit)


@dataclass(**_RECORD)
class BodyPartSummary(Record):
    """A body part's contact, its two-body model at first contact, its verdict and its PFL speeds
    (analysis.impact.body_parts, analysis.pfl.summary)."""

    name: str = metric()
    mount: str = metric()  # "transient" (free) or "clamped"
    body_region: str = metric()
    stiffness_N_per_m: float = metric("N/m")
    damping_N_s_per_m: float = metric("N s/m")
    human_effective_mass_kg: float | None = metric("kg")
    hold_stiffness_N_per_m: float | None = metric("N/m")
    peak_contact_force_N: float = metric("N")
    peak_contact_force_time_s: float | None = metric("s")
    final_contact_force_N: float = metric("N")
    first_contact_time_s: float | None = metric("s")
    max_penetration_m: float = metric("m")
    max_tissue_depth_m: float = metric("m")  # the part's own spring: a cover's compression left out
    max_displacement_m: float = metric("m")
    # a free part's reach and the end stop that holds it there (analysis.impact.reach; None for a clamped part)
    reach_m: float | None = metric("m", optional=True)
    held_at_reach_s: float | None = metric("s", optional=True)
    held_at_reach_until_s: float | None = metric("s", optional=True)
    max_reach_compression_m: float | None = metric("m", optional=True)
    reach_stop_stiffness_N_per_m: float | None = metric("N/m", optional=True)
    impact_peak_force_N: float | None = metric("N")
    approach_speed_m_s: float | None = metric("m/s")
    robot_effective_mass_kg: float | None = metric("kg")
    reduced_mass_kg: float | None = metric("kg")
    arm_body: str = metric(optional=True)
    closed_form_peak_N: float | None = metric("N")
    impact_damping_ratio: float = metric("1", optional=True)
    impact_damped_model_peak_N: float = metric("N", optional=True)
    impact_damped_model_peak_time_s: float = metric("s", optional=True)
    impact_damped_model_duration_s: float | None = metric("s", optional=True)
    iso_transient_limit_N: float = metric("N")
    iso_quasi_static_limit_N: float = metric("N")
    peak_within_transient_limit: bool | None = metric()
    final_within_quasi_static_limit: bool | None = metric()
    peak_over_transient_limit: float = metric("1")
    episodes: tuple[Episode, ...] = metric(record=Episode)
    governing_episode: int | None = metric()  # the index in episodes
    limit_ratio: float = metric("1")
    within_limits: bool | None = metric()
    # a measuring device (kind "device", ISO/PAS 5672)
    device_spring_rate_N_per_mm: float = metric("N/mm", optional=True)
    device_pad_shore_a: float = metric("Shore A", optional=True)
    device_pad_thickness_mm: float = metric("mm", optional=True)
    device_pad_diameter_mm: float = metric("mm", optional=True)
    device_pad_area_cm2: float = metric("cm^2", optional=True)
    device_pad_stiffness_N_per_mm: float = metric("N/mm", optional=True)
    device_stiffness_N_per_mm: float = metric("N/mm", optional=True)
    device_moving_mass_kg: float = metric("kg", optional=True)
    device_peak_force_N: float = metric("N", optional=True)
    device_peak_force_time_s: float | None = metric("s", optional=True)
    device_peak_pressure_N_per_cm2: float = metric("N/cm^2", optional=True)
    # the pressure (analysis.contact_pressure; absent in a run judged on force alone)
    contact_area_cm2: float = metric("cm^2", optional=True)
    peak_pressure_N_per_cm2: float = metric("N/cm^2", optional=True)
    contact_model: str | None = metric(optional=True)
    contact_surface: str | None = metric(optional=True)
    pressure_limit_transient_N_per_cm2: float = metric("N/cm^2", optional=True)
    pressure_limit_quasi_static_N_per_cm2: float = metric("N/cm^2", optional=True)
    pressure_limit_location: str = metric(optional=True)
    final_pressure_N_per_cm2: float = metric("N/cm^2", optional=True)
    final_within_quasi_static_pressure_limit: bool | None = metric(optional=True)
    governing_limit: str | None = metric(optional=True)
    cover_closed_form_peak_N: float | None = metric("N", optional=True)  # with a soft cover in series
    pfl_speed_m_s: float = metric("m/s")  # like with like: a clamped part with mu = m_R (iso.pfl_speed_for_mount)
    pfl_speed_two_body_m_s: float = metric("m/s")  # the standard's two-body mu whatever the mount
    pfl_contact: str = metric()
    tcp_speed_at_contact_mm_s: float | None = metric("mm/s")
    # m_L in its formula speeds: a program's payload at its first contact (with the carried and configured masses)
    payload_kg: float = metric("kg", optional=True)
    pfl_pressure_speed_m_s: float | None = metric("m/s", optional=True)
    pfl_safe_speed_m_s: float = metric("m/s", optional=True)
    pfl_speed_governed_by: str = metric(optional=True)
    beyond_tissue_model: bool = metric()  # deeper than the tissue model reaches, with k x > 2 F_T (analysis.validity)
    # whether the arm let go of it by the run's end (analysis.safety.release)
    released: bool = metric(optional=True)
    clamped_until_s: float | None = metric("s", optional=True)


@dataclass(**_RECORD)
class Summary(Record):
    """The metrics of a run (summary.json): its contact, detection, impact models, ISO/TS 15066 verdict,
    body parts, PFL speeds, settling, joint speeds, validity and where the loop ran."""

    name: str = metric()
    case: str = metric()
    duration_s: float = metric("s")
    peak_contact_force_N: float = metric("N")
    peak_contact_force_time_s: float | None = metric("s")
    final_contact_force_N: float = metric("N")  # the mean over the last FINAL_WINDOW
    first_contact_time_s: float | None = metric("s")
    detection_time_s: float | None = metric("s")
    detection_delay_s: float | None = metric("s")
    max_penetration_m: float = metric("m")
    peak_abs_tau_ext_est_Nm: tuple[float | None, ...] = metric("Nm")  # per joint
    peak_g: tuple[float | None, ...] = metric("1")  # per joint
    spring_torque_capacity_Nm: tuple[float | None, ...] = metric("Nm")
    peak_abs_joint_torque_Nm: tuple[float | None, ...] = metric("Nm")
    saturated_fraction: float = metric("1")
    final_K_Nm_per_rad: tuple[float | None, ...] = metric("Nm/rad")
    min_K_Nm_per_rad: tuple[float | None, ...] = metric("Nm/rad")
    frozen_at_s: float | None = metric("s")
    impact_peak_force_N: float | None = metric("N")  # in the first IMPACT_WINDOW after first contact
    impact_peak_time_after_contact_s: float | None = metric("s")
    post_impact_peak_force_N: float | None = metric("N")
    max_g_before_contact: tuple[float | None, ...] = metric("1")
    # the impact models at the first contact (analysis.impact.impact_estimate) and the retreat
    impact_normal_speed_m_s: float | None = metric("m/s", optional=True)
    impact_effective_mass_kg: float | None = metric("kg", optional=True)
    impact_body: str = metric(optional=True)
    impact_body_part: str = metric(optional=True)
    impact_closed_form_peak_N: float | None = metric("N", optional=True)
    impact_damping_ratio: float = metric("1", optional=True)
    impact_damped_model_peak_N: float = metric("N", optional=True)
    impact_damped_model_peak_time_s: float = metric("s", optional=True)
    impact_damped_model_duration_s: float | None = metric("s", optional=True)
    retreat_m: float = metric("m", optional=True)
    wall_stiffness_N_per_m: float = metric("N/m")
    covers: tuple[CoverSummary, ...] = metric(optional=True, record=CoverSummary)
    # the verdict of the worst body part (or of the wall)
    body_region: str = metric()
    iso_transient_limit_N: float = metric("N")
    iso_quasi_static_limit_N: float = metric("N")
    peak_within_transient_limit: bool | None = metric()
    final_within_quasi_static_limit: bool | None = metric()
    peak_over_transient_limit: float = metric("1")
    worst_body_part: str | None = metric()
    body_parts: tuple[BodyPartSummary, ...] = metric(record=BodyPartSummary)
    # the robot in the PFL formula and the TCP speeds (analysis.pfl)
    robot: str = metric()
    robot_moving_mass_kg: float = metric("kg")
    payload_kg: float = metric("kg")
    payload_in_model_kg: float = metric("kg")
    payload_configured_kg: float = metric("kg")
    iso_robot_reduced_mass_kg: float = metric("kg")
    tcp_speed_at_contact_mm_s: float | None = metric("mm/s")
    peak_tcp_speed_mm_s: float | None = metric("mm/s")
    free_motion_margin: float = metric("1")
    # settling (analysis.settling; absent for an empty recording)
    residual_window_s: tuple[float, float] = metric("s", optional=True)
    residual_tracking_error_rad: tuple[float | None, ...] = metric("rad", optional=True)
    residual_flange_error_mm: float | None = metric("mm", optional=True)
    settling_band_mm: float = metric("mm", optional=True)
    settling_time_s: float | None = metric("s", optional=True)
    # joint speeds against the rated ones (analysis.limits)
    peak_joint_speed_rad_s: tuple[float | None, ...] = metric("rad/s")
    rated_joint_speed_rad_s: tuple[float, ...] | None = metric("rad/s")
    joint_speed_exceeded: tuple[str, ...] = metric()
    peak_speed_over_rated: float | None = metric("1")
    # validity and the verdict (analysis.validity, verdict)
    valid: bool = metric()
    invalid_reasons: tuple[str, ...] = metric()
    invalid_reason_times_s: tuple[float, ...] = metric("s")  # when each reason's rule first broke
    invalid_since_s: float | None = metric("s")  # the earliest of them
    within_limits: bool | None = metric()
    governing_episode: GoverningEpisode | None = metric(record=GoverningEpisode)
    governing_limit: str | None = metric()
    verdict: str = metric()
    # the robot's safety system's stops, with [safety] enabled (analysis.safety.stops)
    safety_stops: tuple[dict, ...] = metric(optional=True)
    # how the run was made (Result.provenance: simulate fills it)
    forced: bool = metric()
    checks_overridden: tuple[str, ...] = metric()
    simulated_from_s: float = metric("s", optional=True)
    simulated_to_s: float = metric("s", optional=True)
    end_rule: str = metric(optional=True)

    @property
    def governing_part(self) -> BodyPartSummary | None:
        """The body part of the governing episode (None: none)."""
        g = self.governing_episode
        return None if g is None else next((p for p in self.body_parts if p.name == g.body_part), None)

    def part(self, name: str) -> BodyPartSummary:
        """The body part called `name` (KeyError naming the run's parts)."""
        for p in self.body_parts:
            if p.name == name:
                return p
        raise KeyError(f"{self.name}: no body part {name!r}; its parts: "
                       + (", ".join(p.name for p in self.body_parts) or "none"))


#: The names of Summary's fields: the top-level keys a summary.json may have.
SUMMARY_KEYS = frozenset(f.name for f in dataclasses.fields(Summary))


#: The names of Summary's fields: the top-level keys a summary.json may have.
SUMMARY_KEYS = frozenset(f.name for f in dataclasses.fields(Summary))
