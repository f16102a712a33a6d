"""Simulated UHF RFID readers (EPC Gen2): link budget, fading, Q-slot singulation and sessions.

The model is written up in ../../docs/rfid_model.md (equations, parameters, chosen values). Every
outcome (which tags are read, how often, with what RSSI and phase) comes out of the mechanisms below;
nothing about a particular tag is written in:

* forward link: P_tag = P_tx - L_cable + G_ant(θ) + G_tag(ψ) - L_pol - FSPL(d) - A_items - L_detune
  + 20 log10|h|, where |h| is the small-scale fading; a tag is energised when P_tag >= its sensitivity;
* reverse link: RSSI = P_tx + 2 (P_tag - P_tx) - L_backscatter + noise (round trip), decoded when
  above the reader sensitivity;
* fading: per tag, a line-of-sight term plus a few plane waves with seeded directions, delays and
  phases, each weighted by the antenna pattern towards it and evaluated at the antenna position, so a
  move of λ/4 or a rotation of a few degrees changes which tags sit in a null;
* A_items: extinction through the items near the line of sight, integrated over a voxel grid of the
  items' extinction cross-sections (books and liquids absorb, metal foil worse);
* each reader drives one port at a time for `dwell_time_s`, hops channel every dwell, and singulates
  by slotted ALOHA with the Gen2 Q algorithm; a successful slot costs 1/max_singulation_rate_hz, so a
  reader never exceeds that rate, and collisions and empty slots make a dense field read slower;
* sessions: a read tag stays quiet for s1_persistence_s (S1), or while powered and
  s2_persistence_s after (S2).

Pure numpy/scipy, no rospy: the simulator node calls `RfidSimulator.step` every simulation step.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Dict, List, Set

import numpy as np
from scipy.spatial import cKDTree

from .world import MATERIALS, RACK_SIDES, Block, World

SPEED_OF_LIGHT_M_S = 299_792_458.0
ETSI_CHANNELS_KHZ = (865_700, 866_300, 866_900, 867_500)      # ETSI EN 302 208, 4 high-power channels
FCC_CHANNELS_KHZ = tuple(902_750 + 500 * i for i in range(50))  # FCC part 15.247, 50 hopping channels
DB_PER_NEPER_POWER = 10.0 / math.log(10.0)                      # 4.343 dB of power per neper of extinction


def _default_extinction():
    # extinction cross-section per item [m²]; a library face (~430 books/m³ of rack) -> ~28 dB/m (docs/rfid_model.md)
    return {"books": 0.015, "apparel": 0.004, "liquid": 0.04, "metal_foil": 0.12, "plastic": 0.002,
            "cardboard": 0.004}


def _default_detuning():
    # loss of a tag mounted on the item [dB]: detuning by the item's dielectric and by the neighbouring tags,
    # plus the item's own absorption around the tag. Books: the label sits between the last pages (§5.2.1),
    # wrapped in water-rich paper and pressed between neighbours; calibrated on library_aisle against
    # Table 5.4 (docs/rfid_model.md). Goods with liquids or foil carry tags made for them (on the neck or cap, on a
    # spacer) and still lose much; garments in piles detune a little.
    return {"books": 19.0, "apparel": 4.0, "liquid": 14.0, "metal_foil": 18.0, "plastic": 2.0, "cardboard": 3.0}


_CHOICES = (("session", ("S1", "S2")), ("region", ("ETSI", "FCC")), ("phase_wrap", ("2pi", "pi")))
_POSITIVE = ("antenna_hpbw_deg", "brownout_margin_db", "dwell_time_s", "max_singulation_rate_hz", "empty_slot_s",
             "collision_slot_s", "s1_persistence_s", "s2_persistence_s", "fading_excess_path_m", "rssi_resolution_db",
             "max_range_m", "geometry_update_m", "fading_time_step_s", "geometry_update_deg", "rssi_skew_shape",
             "fading_vertical_scale")
_NON_NEGATIVE = ("fading_doppler_hz", "cable_loss_db", "detuning_spread_db", "antenna_front_to_back_db",
                 "polarisation_loss_db", "tag_sensitivity_spread_db", "backscatter_loss_db", "query_s",
                 "rssi_noise_db", "rssi_skew_db", "phase_noise_rad", "tag_backscatter_spread_db",
                 "brownout_offset_db", "persistence_spread", "reach_fading_margin_db", "cull_tag_pattern_margin_db",
                 "cull_margin_db")


@dataclass(frozen=True)
class AntennaPort:
    reader: str
    port: int
    frame: str


@dataclass
class RfidConfig:
    """Every parameter of the reader model, with units in the names. Defaults: docs/rfid_model.md."""

    session: str = "S2"                      # "S1" | "S2" (the thesis inventories in S2, §6.1)
    region: str = "ETSI"                     # "ETSI" (4 channels) | "FCC" (50 channels)
    tx_power_dbm: float = 27.0               # conducted power at each port
    cable_loss_db: float = 1.0
    antenna_gain_dbic: float = 8.0           # circular patch, peak gain
    antenna_hpbw_deg: float = 70.0           # half-power beam width
    antenna_front_to_back_db: float = 30.0   # floor behind the patch: its ground plane and the robot's mast
    polarisation_loss_db: float = 3.0        # circular reader antenna, linear tag
    tag_gain_dbi: float = 2.0                # dipole-like tag, peak gain
    tag_pattern_floor_db: float = -15.0      # depth of the tag's null along its axis (meandered dipole)
    tag_sensitivity_dbm: float = -18.0       # mean chip+antenna activation threshold
    tag_sensitivity_spread_db: float = 1.0   # standard deviation of the threshold across tags
    detuning_spread_db: float = 0.5          # mean of the exponential per-tag extra detuning
    brownout_margin_db: float = 3.0          # scale of the reply probability above the activation threshold
    brownout_offset_db: float = 0.05         # added to the margin: a tag right at its threshold replies now and then
    reader_sensitivity_dbm: float = -84.0
    backscatter_loss_db: float = 8.0         # modulation loss of the tag's reply
    tag_backscatter_spread_db: float = 1.0   # std across tags of the reply's strength (modulation efficiency)
    dwell_time_s: float = 0.25               # time a reader stays on one port before switching
    max_singulation_rate_hz: float = 400.0   # singulations per second when every slot succeeds (cap per reader)
    empty_slot_s: float = 0.0004             # airtime of an empty slot (QueryRep + timeout)
    collision_slot_s: float = 0.0009         # airtime of a slot with colliding RN16s
    query_s: float = 0.0005                  # airtime of the Query that opens a round
    q_initial: float = 4.0                   # Gen2 Q algorithm: initial Qfp at each new inventory
    q_step: float = 0.3                      # Gen2 Q algorithm: C (0.1 .. 0.5)
    s1_persistence_s: float = 2.0            # S1 inventoried flag persistence (0.5 .. 5 s)
    s2_persistence_s: float = 2.0            # S2 flag persistence after the tag loses power (>= 2 s)
    persistence_spread: float = 0.0          # std of ln(persistence) across tags (chips differ; Gen2 gives bounds)
    fading_k_factor_db: float = -6.0         # Rice K: line-of-sight power over scattered power
    fading_paths: int = 8                    # scattered plane waves per tag
    fading_vertical_scale: float = 0.5       # vertical part of the waves' directions scaled by this (< 1: flatter)
    fading_excess_path_m: float = 2.0        # mean excess length of a scattered path (frequency selectivity)
    fading_doppler_hz: float = 0.05          # max drift of the scattered waves' phases: people, the swaying mast
    fading_time_step_s: float = 0.25         # the time-varying part of the fading is re-evaluated this often
    rssi_noise_db: float = 0.5               # Gaussian part of the RSSI noise (std)
    rssi_skew_db: float = 0.8                # scale of the left-skewed (gamma) part of the RSSI noise
    rssi_skew_shape: float = 2.0             # shape of that gamma part (smaller: more skewed)
    rssi_resolution_db: float = 0.5          # reported RSSI step (the thesis' reader: 1, whole dBm, eq. 6.2)
    phase_noise_rad: float = 0.1
    phase_wrap: str = "2pi"                  # reported phase in [0, 2π) ("2pi") or [0, π) ("pi", the thesis' reader)
    max_range_m: float = 8.0                 # tags farther than this are never considered (beyond the mean reach)
    geometry_update_m: float = 0.08          # antenna travel before the slowly varying link terms are recomputed
    geometry_update_deg: float = 8.0         # antenna turn before they are recomputed [deg]
    # culling (speed only: margins of the bounds that drop tags which cannot reach their threshold)
    reach_fading_margin_db: float = 6.0      # constructive fading allowed for in the reach radius
    cull_tag_pattern_margin_db: float = 1.0  # change of the tag pattern within geometry_update_m
    cull_margin_db: float = 0.5              # extra margin of the per-geometry bound
    pattern_table_size: int = 2049           # samples of the antenna pattern table over cos(θ) in [-1, 1]
    material_extinction_m2: dict = field(default_factory=_default_extinction)
    material_detuning_db: dict = field(default_factory=_default_detuning)

    @classmethod
    def from_dict(cls, d):
        """A config from a mapping (e.g. ROS parameters); unknown keys and bad values are refused, naming the key."""
        if not isinstance(d, dict):
            raise ValueError(f"rfid config: expected a mapping of parameters, got {type(d).__name__}")
        names = {f.name: f for f in dataclasses.fields(cls)}
        unknown = sorted(set(d) - set(names))
        if unknown:
            raise ValueError(f"rfid config: unknown parameter(s) {', '.join(unknown)}; known: {', '.join(names)}")
        base = cls()
        kwargs = {}
        for key, value in d.items():
            default = getattr(base, key)
            if isinstance(default, dict):
                if not isinstance(value, dict):
                    raise ValueError(f"rfid config: '{key}' must be a mapping material -> number, got {value!r}")
                kwargs[key] = {**default, **value}
            elif isinstance(default, str):
                kwargs[key] = value
            elif isinstance(default, int) and not isinstance(default, bool) and not isinstance(default, float):
                if isinstance(value, bool) or not isinstance(value, int):
                    raise ValueError(f"rfid config: '{key}' must be an integer, got {value!r}")
                kwargs[key] = value
            else:
                if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
                    raise ValueError(f"rfid config: '{key}' must be a finite number, got {value!r}")
                kwargs[key] = float(value)
        cfg = cls(**kwargs)
        cfg.validate()
        return cfg

    def validate(self):
        for key, choices in _CHOICES:
            if getattr(self, key) not in choices:
                raise ValueError(f"rfid config: '{key}' must be one of {', '.join(choices)}, "
                                 f"got {getattr(self, key)!r}")
        for key in _POSITIVE:
            if not getattr(self, key) > 0:
                raise ValueError(f"rfid config: '{key}' must be > 0, got {getattr(self, key)!r}")
        for key in _NON_NEGATIVE:
            if not getattr(self, key) >= 0:
                raise ValueError(f"rfid config: '{key}' must be >= 0, got {getattr(self, key)!r}")
        if not 0 < self.antenna_hpbw_deg < 180:
            raise ValueError(f"rfid config: 'antenna_hpbw_deg' must be in (0, 180), got {self.antenna_hpbw_deg}")
        if not 0 <= self.q_initial <= 15:
            raise ValueError(f"rfid config: 'q_initial' must be in [0, 15], got {self.q_initial}")
        if not 0.1 <= self.q_step <= 0.5:
            raise ValueError(f"rfid config: 'q_step' must be in [0.1, 0.5] (Gen2 C), got {self.q_step}")
        if not 17 <= self.pattern_table_size <= 1_000_001:
            raise ValueError(f"rfid config: 'pattern_table_size' must be in [17, 1000001], "
                             f"got {self.pattern_table_size}")
        if not 0 <= self.fading_paths <= 16:
            raise ValueError(f"rfid config: 'fading_paths' must be in [0, 16], got {self.fading_paths}")
        if 1.0 / self.max_singulation_rate_hz <= 0:
            raise ValueError("rfid config: 'max_singulation_rate_hz' must be > 0")
        for key in ("material_extinction_m2", "material_detuning_db"):
            table = getattr(self, key)
            for m, v in table.items():
                if m not in MATERIALS:
                    raise ValueError(f"rfid config: '{key}' has unknown material '{m}'; known: {', '.join(MATERIALS)}")
                if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v < 0:
                    raise ValueError(f"rfid config: '{key}.{m}' must be a number >= 0, got {v!r}")
            missing = [m for m in MATERIALS if m not in table]
            if missing:
                raise ValueError(f"rfid config: '{key}' lacks material(s) {', '.join(missing)}")

    @property
    def channels_khz(self):
        return ETSI_CHANNELS_KHZ if self.region == "ETSI" else FCC_CHANNELS_KHZ


@dataclass(frozen=True)
class SimRead:
    stamp_s: float
    epc: str
    reader: str
    port: int
    frame: str
    rssi_dbm: float
    phase_rad: float
    frequency_khz: int


@dataclass
class _Geometry:
    """The slowly varying link terms of one antenna port near one pose (see RfidSimulator._geometry)."""

    pos_a: np.ndarray          # antenna position the terms were computed at [m]
    boresight: np.ndarray      # and its boresight (unit vector)
    cand: np.ndarray           # tag indices that may be energised near this pose
    static_db: np.ndarray      # smooth losses [dB]: items on the line of sight, detuning, polarisation, gains
    t_los: np.ndarray          # tag pattern towards the antenna (amplitude)
    pos: np.ndarray            # tag positions (n, 3) [m]
    sens_dbm: np.ndarray       # tag activation thresholds [dBm]
    wave_dir: np.ndarray       # scattered waves' directions (n, m, 3)
    wave_amp_t: np.ndarray     # their amplitudes, tag pattern included (n, m)
    wave_amp_sum: np.ndarray   # sum of those amplitudes (n,)
    wave_path_m: np.ndarray    # excess path minus u_m . x_i (n, m) [m]
    wave_phase: np.ndarray     # phases (n, m) [rad]
    wave_omega: np.ndarray     # phase drift rates (n, m) [rad/s]


@dataclass
class _ReaderState:
    name: str
    ports: list                 # AntennaPort, sorted by port number
    phase_offset_s: float       # where this reader's port cycle starts
    hop: np.ndarray             # channel index per dwell, cycled
    port_phase_rad: np.ndarray  # reader phase offset per (port, channel)
    connected: bool = True
    qfp: float = 4.0
    dwell_no: int = -1
    reads: int = 0
    rounds: int = 0
    slots_success: int = 0
    slots_empty: int = 0
    slots_collision: int = 0
    decode_failures: int = 0
    energised_last: int = 0
    airtime_s: float = 0.0
    cache_key: tuple = ()
    cache: tuple = ()
    geometry: dict = field(default_factory=dict)


class RfidSimulator:
    """N readers with their antenna ports reading the tagged items of a World (see the module docstring)."""

    def __init__(self, world: World, ports: List[AntennaPort], config: RfidConfig, seed: int):
        config.validate()
        if not ports:
            raise ValueError("RfidSimulator: no antenna ports given")
        self.world = world
        self.config = config
        self.seed = int(seed)
        static = np.random.default_rng([self.seed, 0])
        self._rng = np.random.default_rng([self.seed, 1])
        cfg = config
        items = world.items
        self.epcs = [it.epc for it in items]
        n = len(items)
        self.positions = world.item_positions()
        materials = np.array([MATERIALS.index(it.material) for it in items], dtype=int)
        # detuning by the item: the material's mean plus an exponential spread (where on the item the label
        # sits, how close its neighbours are), so some tags are much weaker than most
        self._detune_db = ((np.array([cfg.material_detuning_db[m] for m in MATERIALS])[materials] if n
                            else np.zeros(0)) + static.exponential(cfg.detuning_spread_db, n)
                           if cfg.detuning_spread_db > 0 else
                           (np.array([cfg.material_detuning_db[m] for m in MATERIALS])[materials] if n
                            else np.zeros(0)))
        self._sens_dbm = cfg.tag_sensitivity_dbm + cfg.tag_sensitivity_spread_db * static.standard_normal(n)
        self._dipole = self._tag_dipoles(world, items, materials, static)
        self._tag_phase = static.uniform(0, 2 * np.pi, n)
        # modulation efficiency varies across tags
        self._tag_backscatter_db = cfg.tag_backscatter_spread_db * static.standard_normal(n)
        # fading: M scattered plane waves per tag (direction, amplitude, excess path, phase)
        m = cfg.fading_paths
        dirs = static.standard_normal((n, m, 3))
        dirs[..., 2] *= cfg.fading_vertical_scale  # scatterers are mostly around, less above and below
        dirs /= np.linalg.norm(dirs, axis=2, keepdims=True) + 1e-12
        self._wave_dir = dirs
        amp = static.rayleigh(1.0, (n, m))
        if m:
            amp *= np.sqrt(10 ** (-cfg.fading_k_factor_db / 10) / np.maximum((amp**2).sum(axis=1, keepdims=True), 1e-9))
        self._wave_amp = amp
        # each scattered wave leaves the tag in its own direction: the tag pattern weights it (depolarising
        # multipath fills the dipole's null, so a tag end-on to the antenna lives on scattered power)
        self._wave_amp_t = amp * self._tag_pattern_amp(np.einsum("nmk,nk->nm", dirs, self._dipole))
        self._wave_amp_sum = self._wave_amp_t.sum(axis=1) if m else np.zeros(n)
        self._wave_excess_m = static.exponential(cfg.fading_excess_path_m, (n, m))
        self._wave_phase = static.uniform(0, 2 * np.pi, (n, m))
        # slow temporal fading: each scattered wave's phase drifts at its own rate (the environment moves)
        self._wave_omega = 2 * np.pi * cfg.fading_doppler_hz * static.uniform(-1.0, 1.0, (n, m))
        # antenna pattern exponent: cos(θ)^q is -3 dB at HPBW/2
        self._pattern_q = math.log(0.5) / math.log(math.cos(math.radians(cfg.antenna_hpbw_deg / 2)))
        cos_grid = np.linspace(-1.0, 1.0, cfg.pattern_table_size)
        floor = 10 ** (-cfg.antenna_front_to_back_db / 10)
        self._pattern_lut = np.sqrt(np.maximum(np.clip(cos_grid, 0, 1) ** self._pattern_q, floor))
        self._extinction = _RackExtinction(world, items, materials, cfg)
        self._tree = cKDTree(self.positions) if n else None
        # the best case decides which tags can ever be energised from a distance d (culling only):
        # FSPL(d) <= budget  <=>  d <= λ/(4π) 10^(budget/20), with reach_fading_margin_db of constructive fading
        lam_max = SPEED_OF_LIGHT_M_S / (min(cfg.channels_khz) * 1e3)
        best = (cfg.tx_power_dbm - cfg.cable_loss_db + cfg.antenna_gain_dbic + cfg.tag_gain_dbi
                - cfg.polarisation_loss_db + cfg.reach_fading_margin_db)
        reach_tag = lam_max / (4 * math.pi) * 10 ** ((best - self._detune_db - self._sens_dbm) / 20)
        self._lambda_min_m = SPEED_OF_LIGHT_M_S / (max(cfg.channels_khz) * 1e3)
        self._reach_max_m = min(float(reach_tag.max(initial=0.0)), cfg.max_range_m)
        # session state, shared by all readers (the inventoried flag lives in the tag)
        self._flagged = np.zeros(n, dtype=bool)
        self._flag_time = np.full(n, -np.inf)
        # each chip's flag decays at its own pace: S1 median s1_persistence_s; S2 at least s2_persistence_s
        # (the Gen2 minimum), longer for half the chips. A stream of its own: the world's radio stays the same
        spread = np.exp(cfg.persistence_spread * np.random.default_rng([self.seed, 2]).standard_normal(n))
        self._persist_s = (cfg.s1_persistence_s * spread if cfg.session == "S1"
                           else cfg.s2_persistence_s * np.maximum(spread, 1.0))
        self._last_powered = np.full(n, -np.inf)
        self._ever_energised = np.zeros(n, dtype=bool)
        self._ever_read = np.zeros(n, dtype=bool)
        self._step_count = 0
        by_reader = {}
        for p in ports:
            by_reader.setdefault(p.reader, []).append(p)
        self._readers = {}
        channels = cfg.channels_khz
        for k, name in enumerate(sorted(by_reader)):
            plist = sorted(by_reader[name], key=lambda p: p.port)
            self._readers[name] = _ReaderState(
                name=name, ports=plist, phase_offset_s=cfg.dwell_time_s * k / max(1, len(by_reader)),
                hop=static.permutation(len(channels)),
                port_phase_rad=static.uniform(0, 2 * np.pi, (len(plist), len(channels))), qfp=cfg.q_initial)

    # ------------------------------------------------------------------ public API
    @property
    def readers(self) -> List[str]:
        return list(self._readers)

    def set_reader_connected(self, reader: str, connected: bool) -> None:
        if reader not in self._readers:
            raise KeyError(f"unknown reader '{reader}'; known: {', '.join(self._readers)}")
        self._readers[reader].connected = bool(connected)

    def stats(self) -> dict:
        return {
            "readers": {r.name: {"connected": r.connected, "reads": r.reads, "rounds": r.rounds,
                                 "slots_success": r.slots_success, "slots_empty": r.slots_empty,
                                 "slots_collision": r.slots_collision, "decode_failures": r.decode_failures,
                                 "energised_last": r.energised_last, "airtime_s": r.airtime_s}
                        for r in self._readers.values()},
            "reads": sum(r.reads for r in self._readers.values()),
            "tags": len(self.epcs),
            "tags_energised": int(self._ever_energised.sum()),
            "tags_read": int(self._ever_read.sum()),
            "steps": self._step_count,
        }

    def read_epcs(self) -> Set[str]:
        """EPCs read at least once since construction (ground-truth comparisons in tests and benches)."""
        return {self.epcs[i] for i in np.flatnonzero(self._ever_read)}

    def forward_power_dbm(self, antenna_pose, channel_index=0):
        """Power reaching each tag [dBm] from one antenna at `antenna_pose` (4x4) on a channel; -inf where the
        tag is out of any possible reach. For diagnostics and tests; touches no reader or session state."""
        probe = _ReaderState(name="probe", ports=[AntennaPort("probe", 1, "probe")], phase_offset_s=0.0,
                             hop=np.zeros(1, dtype=int), port_phase_rad=np.zeros((1, len(self.config.channels_khz))))
        cand, one_way, _ = self._link(probe, 0, int(channel_index), np.asarray(antenna_pose, dtype=float))
        out = np.full(len(self.epcs), -np.inf)
        out[cand] = self.config.tx_power_dbm + one_way
        return out

    def step(self, t_s: float, dt_s: float, antenna_poses: Dict[str, np.ndarray]) -> List[SimRead]:
        """Reads singulated in [t_s, t_s + dt_s), sorted by stamp; poses: antenna frame -> 4x4 antenna->world."""
        if not dt_s > 0:
            return []
        out = []
        names = list(self._readers)
        shift = self._step_count % len(names)  # no reader always gets the first go at a shared tag
        for name in names[shift:] + names[:shift]:
            out.extend(self._step_reader(self._readers[name], float(t_s), float(t_s) + float(dt_s), antenna_poses))
        self._step_count += 1
        out.sort(key=lambda r: r.stamp_s)
        return out

    # ------------------------------------------------------------------ one reader
    def _step_reader(self, rd, t0, t1, poses):
        cfg = self.config
        dwell = cfg.dwell_time_s
        reads = []
        t = t0
        while t < t1 - 1e-12:
            k = int(math.floor((t + rd.phase_offset_s) / dwell + 1e-9))
            seg_end = min(t1, (k + 1) * dwell - rd.phase_offset_s)
            if seg_end <= t:
                seg_end = min(t1, t + dwell)
            port_i = k % len(rd.ports)
            if k != rd.dwell_no:  # a new dwell: new port, new channel, new inventory round (Qfp reset)
                rd.dwell_no = k
                rd.qfp = cfg.q_initial
            if rd.connected:
                reads.extend(self._inventory(rd, port_i, k, t, seg_end, poses))
            t = seg_end
        return reads

    def _geometry(self, rd, port_i, pos_a, boresight):
        """Slowly varying terms of the active port's links, recomputed when the antenna moved geometry_update_m
        or turned more than geometry_update_deg.

        Returns a _Geometry: the tags that can be energised from near this pose, their losses that vary
        smoothly with the antenna position (items along the line of sight, detuning, polarisation, cable,
        minus the antenna's and the tag's peak gains), the tag's amplitude pattern towards the antenna, and
        the candidates' fading terms gathered once, so that each step only evaluates them.
        """
        cfg = self.config
        geo = rd.geometry.get(port_i)
        turn_rad = math.radians(cfg.geometry_update_deg)
        if (geo is not None and np.sum((geo.pos_a - pos_a) ** 2) < cfg.geometry_update_m**2
                and float(geo.boresight @ boresight) > math.cos(turn_rad)):
            return geo
        if self._tree is None:
            cand = np.zeros(0, dtype=int)
        else:
            cand = np.asarray(self._tree.query_ball_point(pos_a, self._reach_max_m + cfg.geometry_update_m),
                              dtype=int)
        v = self.positions[cand] - pos_a
        d = np.sqrt(np.maximum(np.einsum("ij,ij->i", v, v), 1e-4))
        u = v / d[:, None]
        t_los = self._tag_pattern_amp(np.einsum("ij,ij->i", self._dipole[cand], u))
        static = (self._detune_db[cand] - cfg.tag_gain_dbi + cfg.polarisation_loss_db + cfg.cable_loss_db
                  - cfg.antenna_gain_dbic)
        # best case while this geometry holds: the boresight up to 2 x geometry_update_deg closer to the tag,
        # every scattered wave in phase, the antenna geometry_update_m closer
        theta = np.arccos(np.clip(u @ boresight, -1.0, 1.0))
        g_best = self._pattern_amp(np.cos(np.maximum(theta - 2 * turn_rad, 0.0)))
        d_min = np.maximum(d - cfg.geometry_update_m, 0.01)
        # (the tag pattern towards the antenna also changes a little within geometry_update_m)
        best = (cfg.tx_power_dbm - static + cfg.cull_tag_pattern_margin_db
                + 20 * np.log10(g_best * t_los + np.sqrt(g_best) * self._wave_amp_sum[cand])
                - 20 * np.log10(4 * np.pi * d_min / self._lambda_min_m) + cfg.cull_margin_db) - self._sens_dbm[cand]
        keep = best >= 0
        cand, static, best, t_los = cand[keep], static[keep], best[keep], t_los[keep]
        # the items along the line of sight, only for the tags that free space alone leaves in reach
        ext = self._extinction.path_db(self.positions[cand], pos_a, self._reach_max_m)
        keep = best - ext >= 0
        cand, static, t_los = cand[keep], static[keep] + ext[keep], t_los[keep]
        pos = self.positions[cand]
        wave_dir = self._wave_dir[cand]
        geo = _Geometry(
            pos_a=pos_a.copy(), boresight=boresight.copy(), cand=cand, static_db=static, t_los=t_los, pos=pos,
            sens_dbm=self._sens_dbm[cand], wave_dir=wave_dir, wave_amp_t=self._wave_amp_t[cand],
            wave_amp_sum=self._wave_amp_sum[cand],
            # u_m . (p - x_i) + excess = u_m . p + (excess - u_m . x_i): the tag-fixed part, once
            wave_path_m=self._wave_excess_m[cand] - np.einsum("nmk,nk->nm", wave_dir, pos),
            wave_phase=self._wave_phase[cand], wave_omega=self._wave_omega[cand])
        rd.geometry[port_i] = geo
        return geo

    def _link(self, rd, port_i, ch_i, pose, t_s=0.0):
        """Energisable candidates of the active port, their one-way link gain [dB] and round-trip phase [rad]."""
        cfg = self.config
        t_fading = (math.floor(t_s / cfg.fading_time_step_s) * cfg.fading_time_step_s
                    if cfg.fading_doppler_hz > 0 else 0.0)
        key = (port_i, ch_i, t_fading)
        if rd.cache_key == key and np.array_equal(rd.cache[0], pose):
            return rd.cache[1]
        pos_a = pose[:3, 3]
        boresight = pose[:3, 0]
        geo = self._geometry(rd, port_i, pos_a, boresight)
        lam = SPEED_OF_LIGHT_M_S / (cfg.channels_khz[ch_i] * 1e3)
        k_wave = 2 * np.pi / lam
        rel = pos_a - geo.pos                                    # tag -> antenna
        d = np.sqrt(np.maximum(np.einsum("ij,ij->i", rel, rel), 1e-4))
        g_los = self._pattern_amp(-(rel @ boresight) / d)
        fspl = 20 * np.log10(d) + 20 * np.log10(4 * np.pi / lam)
        # cull: even with every scattered wave in phase the tag would stay below its threshold
        bound = (cfg.tx_power_dbm - geo.static_db - fspl
                 + 20 * np.log10(g_los * geo.t_los + np.sqrt(g_los) * geo.wave_amp_sum))
        keep = np.flatnonzero(bound >= geo.sens_dbm)
        d, g_los, fspl = d[keep], g_los[keep], fspl[keep]
        wave_dir = geo.wave_dir[keep]
        # fading: LOS plus scattered plane waves, each weighted by the pattern towards the tag and towards
        # its own arrival direction, evaluated at the antenna position (eq. in docs/rfid_model.md)
        g_waves = self._pattern_amp(wave_dir @ boresight)
        psi = k_wave * (wave_dir @ pos_a + geo.wave_path_m[keep]) + geo.wave_phase[keep]
        if t_fading:
            psi += geo.wave_omega[keep] * t_fading
        scattered = np.sum(geo.wave_amp_t[keep] * np.sqrt(g_los[:, None] * g_waves) * np.exp(-1j * psi), axis=1)
        h = g_los * geo.t_los[keep] * np.exp(-1j * k_wave * d) + scattered
        h_db = 20 * np.log10(np.abs(h) + 1e-9)
        one_way = h_db - geo.static_db[keep] - fspl
        phase = -2 * np.angle(h)
        res = (geo.cand[keep], one_way, phase)
        rd.cache_key = key
        rd.cache = (pose.copy(), res)
        return res

    def _tag_pattern_amp(self, cos_axis):
        """Amplitude pattern of the tag's dipole relative to its peak: sin(ψ) from its axis, floored."""
        floor = 10 ** (self.config.tag_pattern_floor_db / 10)
        return np.sqrt(np.maximum(1.0 - np.clip(cos_axis, -1.0, 1.0) ** 2, floor))

    def _pattern_amp(self, cos_theta):
        """Amplitude pattern of the patch relative to its peak: cos^q(θ) in power, floored behind the patch."""
        size = self.config.pattern_table_size
        idx = np.clip(((cos_theta + 1.0) * (size - 1) / 2.0).astype(int), 0, size - 1)
        return self._pattern_lut[idx]

    def _inventory(self, rd, port_i, dwell_no, t0, t1, poses):
        cfg = self.config
        port = rd.ports[port_i]
        pose = poses.get(port.frame)
        if pose is None:
            raise ValueError(f"antenna_poses lacks frame '{port.frame}' (reader {rd.name} port {port.port}); "
                             f"pass a 4x4 antenna->world transform for every antenna frame")
        pose = np.asarray(pose, dtype=float)
        channels = cfg.channels_khz
        ch_i = int(rd.hop[(dwell_no // len(rd.ports)) % len(rd.hop)]) if cfg.region == "ETSI" else int(
            rd.hop[dwell_no % len(rd.hop)])
        cand, one_way, phase = self._link(rd, port_i, ch_i, pose, t0)
        p_tag = cfg.tx_power_dbm + one_way
        powered = p_tag >= self._sens_dbm[cand]
        idx = cand[powered]
        rd.energised_last = int(idx.size)
        # session flags: S2 quiet while powered and s2_persistence_s after; S1 quiet s1_persistence_s after a read
        self._expire_flags(idx, t0)
        self._last_powered[idx] = t1
        self._ever_energised[idx] = True
        if idx.size == 0:
            return []
        rssi_mean = (cfg.tx_power_dbm + 2 * one_way[powered] - cfg.backscatter_loss_db + self._tag_backscatter_db[idx])
        ph = phase[powered]
        # a tag close to its threshold browns out during the reader's amplitude modulation and misses the
        # round: it replies with probability 1 - exp(-margin / brownout_margin_db)
        p_reply = 1.0 - np.exp(-(p_tag[powered] - self._sens_dbm[idx] + cfg.brownout_offset_db)
                               / cfg.brownout_margin_db)
        reads = []
        t = t0
        t_succ = 1.0 / cfg.max_singulation_rate_hz
        wrap_rad = np.pi if cfg.phase_wrap == "pi" else 2 * np.pi
        rng = self._rng
        while True:
            if t + cfg.query_s + t_succ > t1:
                break
            eligible = np.flatnonzero(~self._flagged[idx])
            if eligible.size == 0:
                break
            replying = eligible[rng.random(eligible.size) < p_reply[eligible]]
            if replying.size == 0:
                # nobody answers: the reader repeats empty one-slot rounds; skip them in one go (geometric)
                p_none = float(np.prod(1.0 - p_reply[eligible]))
                if p_none > 1.0 - 1e-9:
                    break
                empty_round_s = cfg.query_s + cfg.empty_slot_s
                skipped = int(rng.geometric(1.0 - p_none))
                t_next = t + skipped * empty_round_s
                n_done = skipped if t_next <= t1 else int((t1 - t) // empty_round_s)
                rd.rounds += n_done
                rd.slots_empty += n_done
                rd.airtime_s += n_done * empty_round_s
                rd.qfp = 0.0
                if t_next > t1:
                    break
                t = t_next
                for _ in range(64):
                    replying = eligible[rng.random(eligible.size) < p_reply[eligible]]
                    if replying.size:
                        break
                if replying.size == 0:
                    continue
            eligible = replying
            q = int(min(15, max(0, round(rd.qfp))))
            n_slots = 1 << q
            slot_of = rng.integers(0, n_slots, eligible.size)
            counts = np.bincount(slot_of, minlength=n_slots)
            dur = np.where(counts == 0, cfg.empty_slot_s, np.where(counts == 1, t_succ, cfg.collision_slot_s))
            ends = t + cfg.query_s + np.cumsum(dur)
            qtraj = rd.qfp + np.cumsum(np.where(counts == 0, -cfg.q_step, np.where(counts > 1, cfg.q_step, 0.0)))
            qround = np.rint(np.clip(qtraj, 0, 15)).astype(int)
            changed = np.flatnonzero(qround != q)
            last = int(changed[0]) if changed.size else n_slots - 1   # QueryAdjust after that slot
            fits = np.flatnonzero(ends > t1)
            if fits.size:
                last = min(last, int(fits[0]) - 1)
            if last < 0:
                break
            c = counts[: last + 1]
            rd.rounds += 1
            rd.slots_success += int((c == 1).sum())
            rd.slots_empty += int((c == 0).sum())
            rd.slots_collision += int((c > 1).sum())
            rd.airtime_s += float(ends[last] - t)
            sel = np.flatnonzero((counts[slot_of] == 1) & (slot_of <= last))  # positions in `eligible`
            single = eligible[sel]
            if single.size:
                noise = (cfg.rssi_noise_db * rng.standard_normal(single.size)
                         - (rng.gamma(cfg.rssi_skew_shape, cfg.rssi_skew_db, single.size)
                            - cfg.rssi_skew_shape * cfg.rssi_skew_db))
                rssi = rssi_mean[single] + noise
                ok = rssi >= cfg.reader_sensitivity_dbm
                rd.decode_failures += int((~ok).sum())
                sel, single, rssi = sel[ok], single[ok], rssi[ok]
                tags = idx[single]
                stamps = ends[slot_of[sel]]
                self._flagged[tags] = True
                self._flag_time[tags] = stamps
                self._ever_read[tags] = True
                rssi_q = np.round(rssi / cfg.rssi_resolution_db) * cfg.rssi_resolution_db
                phases = np.mod(ph[single] + self._tag_phase[tags] + rd.port_phase_rad[port_i, ch_i]
                                + cfg.phase_noise_rad * rng.standard_normal(single.size), wrap_rad)
                freq = channels[ch_i]
                for j, tag in enumerate(tags):
                    reads.append(SimRead(float(stamps[j]), self.epcs[tag], rd.name, port.port, port.frame,
                                         float(rssi_q[j]), float(phases[j]), freq))
                rd.reads += int(tags.size)
            rd.qfp = float(np.clip(qtraj[last], 0, 15))
            t = float(ends[last])
        return reads

    def _expire_flags(self, idx, t):
        cfg = self.config
        if cfg.session == "S1":
            expired = self._flagged & (t - self._flag_time >= self._persist_s)
        else:
            expired = self._flagged & (t - self._last_powered >= self._persist_s)
        self._flagged[expired] = False

    @staticmethod
    def _tag_dipoles(world, items, materials, rng):
        """Dipole axis of each tag: books in the page plane (across the shelf, §5.2.1), other goods anywhere."""
        n = len(items)
        axis = rng.standard_normal((n, 3))
        alpha = rng.uniform(0, np.pi, n)
        books = MATERIALS.index("books")
        yaw_of = {r.id: r.pose.yaw for r in world.racks}
        for i, it in enumerate(items):
            if materials[i] == books:
                # the page plane is normal to the rack's length axis; the tag lies in it at a random angle
                yaw = yaw_of.get(it.block.rsplit(":", 3)[0], 0.0) if it.block else 0.0
                across = np.array([-math.sin(yaw), math.cos(yaw), 0.0])
                axis[i] = math.cos(alpha[i]) * np.array([0.0, 0.0, 1.0]) + math.sin(alpha[i]) * across
        return axis / (np.linalg.norm(axis, axis=1, keepdims=True) + 1e-12)


class _RackExtinction:
    """Extinction through the items stored in the racks, integrated along lines of sight.

    Each face of a rack is a box (the rack's half towards that face, from the lowest shelf to the top)
    filled with its items; its extinction coefficient is κ = Σσ / V [1/m] (σ: the items' extinction
    cross-sections, V: the box volume), so κ·L is the number of items a line of length L inside it
    meets, weighted by how much each absorbs — a cheap count of the items near the line of sight.
    A tag deep in a packed shelf, one seen at a grazing angle, and one behind a rack lose more.
    """

    def __init__(self, world, items, materials, cfg):
        sigma = np.array([cfg.material_extinction_m2[m] for m in MATERIALS])[materials] if len(items) else []
        per_box = {}
        for i, it in enumerate(items):
            if it.block:
                b = Block.parse(it.block)
                per_box[(b.rack, b.side)] = per_box.get((b.rack, b.side), 0.0) + float(sigma[i])
        boxes = []
        for r in world.racks:
            two = len(r.faces) == 2
            for side in r.faces:
                total = per_box.get((r.id, side), 0.0)
                if total <= 0:
                    continue
                if two:  # the half of the rack behind this face
                    y0, y1 = (0.0, r.depth / 2) if side == RACK_SIDES[0] else (-r.depth / 2, 0.0)
                else:
                    y0, y1 = -r.depth / 2, r.depth / 2
                z0, z1 = r.shelf_heights[0], r.height
                vol = r.length * (y1 - y0) * max(z1 - z0, 1e-3)
                boxes.append((r.pose.x, r.pose.y, r.pose.yaw, -r.length / 2, r.length / 2, y0, y1, z0, z1,
                              total / vol))
        self.boxes = np.array(boxes, dtype=float).reshape(-1, 10)
        # bounding circle of each box in the plane, to skip boxes far from a segment
        self.radius = np.hypot(self.boxes[:, 4], np.maximum(np.abs(self.boxes[:, 5]), np.abs(self.boxes[:, 6])))

    def path_db(self, tags, antenna, reach_m):
        """Extinction [dB] along each tag -> antenna segment; tags: (n, 3), antenna: (3,)."""
        out = np.zeros(len(tags))
        if len(tags) == 0 or len(self.boxes) == 0:
            return out
        near = np.hypot(self.boxes[:, 0] - antenna[0], self.boxes[:, 1] - antenna[1]) <= reach_m + self.radius
        for bx, by, byaw, x0, x1, y0, y1, z0, z1, kappa in self.boxes[near]:
            c, s = math.cos(byaw), math.sin(byaw)
            # segment from the tag (t = 0) to the antenna (t = 1), in the box frame
            px, py = tags[:, 0] - bx, tags[:, 1] - by
            lx, ly = c * px + s * py, -s * px + c * py
            ax, ay = antenna[0] - bx, antenna[1] - by
            dx, dy = (c * ax + s * ay) - lx, (-s * ax + c * ay) - ly
            dz = antenna[2] - tags[:, 2]
            t_in = np.zeros(len(tags))
            t_out = np.ones(len(tags))
            for p0, dp, lo, hi in ((lx, dx, x0, x1), (ly, dy, y0, y1), (tags[:, 2], dz, z0, z1)):
                with np.errstate(divide="ignore", invalid="ignore"):
                    ta = (lo - p0) / dp
                    tb = (hi - p0) / dp
                parallel = np.abs(dp) < 1e-12
                inside = (p0 >= lo) & (p0 <= hi)
                tmin = np.where(parallel, np.where(inside, -np.inf, np.inf), np.minimum(ta, tb))
                tmax = np.where(parallel, np.where(inside, np.inf, -np.inf), np.maximum(ta, tb))
                t_in = np.maximum(t_in, tmin)
                t_out = np.minimum(t_out, tmax)
            length = np.maximum(t_out - t_in, 0.0) * np.sqrt(dx * dx + dy * dy + dz * dz)
            out += kappa * length
        return DB_PER_NEPER_POWER * out
