"""Taichi kernel of the Walcott (2014) crossbridge ensemble: fused, synchronous steps.

The lattice is ``n`` sites split into periodic chains of ``chain`` sites (one ring of all
``n`` sites when ``chain == 0``). Site ``q`` holds one motor, attached (flag 1) or not.
An attached motor stores its *anchor* ``a = x - L``, so that its strain ``x = a + L(t)``
follows the imposed length exactly without a per-step write.

Each time step advances every motor from ``t_m`` to ``t_{m+1}``:

1. the strain of an attached motor is taken at the end of the step, ``x = a + L_{m+1}``
   (the length change of the step is applied *before* the transitions);
2. transitions are decided from the flags at the start of the step, so no motor sees a
   neighbour's update of the same step and the result does not depend on scheduling: a
   domain sweeps its sites in order with the old flags of sites i-C..i+C in two bit
   windows, loaded before the sweep overwrites them, so it updates its flags in place;
3. a detached motor attaches with probability ``p_att[slot, k]``, tabulated by the host
   for the step (``k = max(0, min(i, C) + min(j, C) - C)``: β = ε^{k/C} is the Methods'
   five cases in one formula; the kernel gets the table as thresholds for the raw 32-bit
   random number, ``threshold_tables``); its strain is drawn from N(0, 1/D) by Box-Muller; an
   attached motor detaches with probability ``1 - exp(-dt g(x))``,
   ``g(x) = exp(-E (x + 1)) / K``, i.e. ``h = rate_m · exp(-E a)`` with the per-step
   ``rate_m = (dt/K) exp(-E (1 + L_{m+1}))`` and ``exp(-E a)`` stored at attachment, so
   the common path needs no transcendental function;
4. per-segment sums of ``s`` and ``s a`` are reduced in a fixed order, so the tension is
   bitwise independent of the thread count.

Random numbers are counter-based: splitmix64's mixer applied to
``key + counter * GOLDEN`` with ``counter = ((step * 4 + stream) << 32) | index``. The
decision stream uses ``index = site >> 1`` and gives sites 2k and 2k+1 the high and low
32 bits of one hash; the strain stream (Box-Muller, only for attaching motors) uses
``index = site``. The NumPy twin (``hybridloop.models.crossbridge_numpy``) uses the same streams
bit for bit.

Neighbour distances come from two 32-bit windows of old flags that slide with the site
(nearest neighbour in the top bit, distance = count of leading zeros + 1), so each site
costs O(1) whatever C.

One kernel launch (``advance``) performs up to ``launch_steps`` steps without any
synchronisation between threads, by overlapped tiling: the lattice is cut into domains
(contiguous pieces of a chain); each domain copies its sites plus ``steps·C`` ghost sites
on each side (information travels C sites per step) into private scratch, steps the
shrinking valid region, and writes back only its own sites. Ghost sites are recomputed
redundantly but identically (same rules, same counter-based random numbers), so the
result equals the global synchronous update for any domain cut. The global state is
double-buffered between launches, so no domain reads what another writes. This amortises
the thread pool's wake-up (about a millisecond per parallel task on this VM class) over
many steps. The domain cut is fixed by n and the chain layout, never by the thread count,
so the per-domain partial sums, and hence the tension, are bitwise reproducible.
"""

from dataclasses import dataclass

import taichi as ti

GOLDEN = 0x9E3779B97F4A7C15
MIX1 = 0xBF58476D1CE4E5B9
MIX2 = 0x94D049BB133111EB
TWO_M32 = 2.0**-32
LAUNCH_STEPS = 16  # most steps per launch (ghost zone C·LAUNCH_STEPS sites per side)
DOMAIN_SITES = 8192  # target sites per domain, at most MAX_DOMAINS domains
MAX_DOMAINS = 64
CHUNK = 512  # Taichi's CPU scheduler hands out at least 512 loop items per task
STREAM_DECIDE, STREAM_STRAIN = 0, 1
TABLE = 64  # attachment thresholds per step, one per value of the two windows' clz sum


@dataclass(frozen=True)
class KernelConfig:
    """Everything the compiled kernel depends on (``dt``, ε and L arrive per step)."""

    n: int
    C: int = 11
    D: float = 100.0
    E: float = 1.0
    K: float = 0.2
    chain: int = 0  # sites per periodic chain; 0: one ring of all n sites
    gaps: bool = False  # distance convention: True counts empty sites (adjacent = 0)
    groups: int = 1  # independent sub-ensembles (sets of whole chains) summed separately
    block: int = 256  # steps whose tables and observables are held on the device

    @property
    def chain_length(self) -> int:
        """Sites per chain: ``chain``, else one ring per group."""
        return self.chain or self.n // self.groups

    @property
    def chains(self) -> int:
        return self.n // self.chain_length

    @property
    def domains_per_chain(self) -> int:
        wanted = min(MAX_DOMAINS, max(1, self.n // DOMAIN_SITES))
        return max(1, min(self.chain_length // (4 * self.C), round(wanted / self.chains)))

    @property
    def domains(self) -> int:
        return self.chains * self.domains_per_chain

    @property
    def domain_extent(self) -> int:
        """Scratch sites of one domain: its largest piece plus the two ghost zones."""
        return -(-self.chain_length // self.domains_per_chain) + 2 * LAUNCH_STEPS * self.C


def threshold_tables(config: KernelConfig, p_att, rate):
    """The kernel's per-step tables from the host's: ``p_att[m, k]`` spread over the
    windows' clz sum c (k = max(0, c + 2 - 2·shift - C), see ``_step``) and, like ``rate``,
    scaled by 2^32, so the kernel compares the raw 32-bit half of a hash (u = 2^32 U,
    exact) with no multiply and no index arithmetic. Scaling by a power of two is exact, so
    every comparison decides as with the unscaled U (thresholds above 2^-1022)."""
    import numpy as np

    shift = 1 if config.gaps else 0
    k = np.clip(np.arange(TABLE) + 2 - 2 * shift - config.C, 0, config.C)
    return np.ascontiguousarray(p_att[:, k]) * 2.0**32, rate * 2.0**32


@ti.func
def mix64(z: ti.u64) -> ti.u64:
    z = (z ^ (z >> ti.u64(30))) * ti.u64(MIX1)
    z = (z ^ (z >> ti.u64(27))) * ti.u64(MIX2)
    return z ^ (z >> ti.u64(31))


@ti.func
def counter_hash(key: ti.u64, step: ti.i64, stream: ti.i64, site: ti.i32) -> ti.u64:
    counter = (ti.cast(step * 4 + stream, ti.u64) << ti.u64(32)) | ti.cast(site, ti.u64)
    return mix64(key + counter * ti.u64(GOLDEN))


@ti.data_oriented
class CrossbridgeKernel:
    """State fields and the fused multi-step launch of one ensemble (Taichi initialised first).

    Global state (double-buffered by launch, index ``buf``): ``flags`` (u8), ``anchor``
    ``a = x - L`` and ``boltz = exp(-E a)`` (f64) of every site. Scratch per domain,
    updated in place step by step: ``s_flags``, ``s_anchor``, ``s_boltz``.
    """

    def __init__(self, config: KernelConfig):
        if config.n % config.chain_length or config.chain_length < 2 * config.C + 2:
            raise ValueError("n must be a multiple of chain, and chains longer than 2C+1")
        if config.chains % config.groups:
            raise ValueError("the chains must split evenly into the groups")
        if not 1 <= config.C <= 30:
            raise ValueError("C must lie in 1..30 (the neighbour windows are 32-bit words)")
        if config.block < LAUNCH_STEPS:
            raise ValueError(f"block must hold at least {LAUNCH_STEPS} steps")
        self.config = cfg = config
        d, e = cfg.domains, cfg.domain_extent
        self.flags = ti.field(ti.u8, shape=(2, cfg.n))
        self.anchor = ti.field(ti.f64, shape=(2, cfg.n))
        self.boltz = ti.field(ti.f64, shape=(2, cfg.n))
        # one shape for the three: one index serves every access to a site's state
        self.s_flags = ti.field(ti.u8, shape=(d, e + 1))  # +1: the window's last look-ahead
        self.s_anchor = ti.field(ti.f64, shape=(d, e + 1))
        self.s_boltz = ti.field(ti.f64, shape=(d, e + 1))
        self.partial = ti.field(ti.f64, shape=(LAUNCH_STEPS, d, 2))
        self.p_att = ti.field(ti.f64, shape=(cfg.block, TABLE))  # see threshold_tables
        self.length = ti.field(ti.f64, shape=cfg.block)  # L at the end of each step
        self.rate = ti.field(ti.f64, shape=cfg.block)  # 2^32 (dt/K) exp(-E (1 + L)) per step
        # Σ s, Σ s·a of each group after each step
        self.obs = ti.field(ti.f64, shape=(cfg.block, cfg.groups, 2))
        self.key = ti.field(ti.u64, shape=())

    @ti.kernel
    def load(self, buf: ti.i32, flags: ti.types.ndarray(dtype=ti.u8, ndim=1),
             anchor: ti.types.ndarray(dtype=ti.f64, ndim=1)):
        for q in range(self.config.n):
            self.flags[buf, q] = flags[q]
            self.anchor[buf, q] = anchor[q]
            self.boltz[buf, q] = ti.exp(-self.config.E * anchor[q])

    @ti.kernel
    def store(self, buf: ti.i32, flags: ti.types.ndarray(dtype=ti.u8, ndim=1),
              anchor: ti.types.ndarray(dtype=ti.f64, ndim=1)):
        for q in range(self.config.n):
            flags[q] = self.flags[buf, q]
            anchor[q] = self.anchor[buf, q]

    @ti.func
    def _bounds(self, d: ti.i32):
        m = ti.static(self.config.chain_length)
        dpc = ti.static(self.config.domains_per_chain)
        chain_lo = (d // dpc) * m
        k = d % dpc
        return chain_lo, chain_lo + (k * m) // dpc, chain_lo + ((k + 1) * m) // dpc

    @ti.func
    def _wrap(self, chain_lo: ti.i32, p: ti.i32) -> ti.i32:
        """Site of the unwrapped position ``p`` on the periodic chain starting at chain_lo."""
        m = ti.static(self.config.chain_length)
        lift = ti.static(m * (LAUNCH_STEPS * self.config.C // m + 2))  # makes p - chain_lo > 0
        return chain_lo + ti.raw_mod(p - chain_lo + lift, m)

    @ti.kernel
    def advance(self, first_step: ti.i64, slot0: ti.i32, steps: ti.i32, buf: ti.i32):
        C = ti.static(self.config.C)
        m = ti.static(self.config.chain_length)
        for item in range(self.config.domains * CHUNK):
            if item % CHUNK == 0:  # one domain per scheduler task
                d = item // CHUNK
                chain_lo, lo, hi = self._bounds(d)
                halo = steps * C
                q = self._wrap(chain_lo, lo - halo)
                for i in range(hi - lo + 2 * halo):  # copy in, ghost zones included
                    self.s_flags[d, i] = self.flags[buf, q]
                    self.s_anchor[d, i] = self.anchor[buf, q]
                    self.s_boltz[d, i] = self.boltz[buf, q]
                    q += 1
                    if q == chain_lo + m:
                        q = chain_lo
                for s in range(steps):
                    margin = (steps - 1 - s) * C
                    self._step(d, s, slot0 + s, first_step + s, halo - margin,
                               halo + hi - lo + margin, halo, halo + hi - lo,
                               self._wrap(chain_lo, lo - margin), chain_lo)
                for i in range(hi - lo):  # copy out the domain's own sites
                    self.flags[1 - buf, lo + i] = self.s_flags[d, halo + i]
                    self.anchor[1 - buf, lo + i] = self.s_anchor[d, halo + i]
                    self.boltz[1 - buf, lo + i] = self.s_boltz[d, halo + i]
        for _ in range(1):  # serial: a fixed summation order
            per_group = ti.static(self.config.domains // self.config.groups)
            for s in range(steps):
                for grp in range(self.config.groups):
                    s_tot = 0.0
                    sa_tot = 0.0
                    for d in range(grp * per_group, (grp + 1) * per_group):
                        s_tot += self.partial[s, d, 0]
                        sa_tot += self.partial[s, d, 1]
                    self.obs[slot0 + s, grp, 0] = s_tot
                    self.obs[slot0 + s, grp, 1] = sa_tot

    @ti.func
    def _step(self, d: ti.i32, s: ti.i32, row: ti.i32, step: ti.i64, i0: ti.i32, i1: ti.i32,
              own0: ti.i32, own1: ti.i32, q0: ti.i32, chain_lo: ti.i32):
        """Step scratch sites [i0, i1) of domain d (site of i0: q0) in place; sums over the
        domain's own sites [own0, own1) go to partial[s, d]."""
        C = ti.static(self.config.C)
        m = ti.static(self.config.chain_length)
        shift = ti.static(1 if self.config.gaps else 0)
        mask = ti.static(((1 << self.config.C) - 1) << (32 - self.config.C))
        # A set bit just past the capped distance: clz(window | cap) + 1 - shift is then the
        # capped distance min(i, C) of either convention without a compare (lattice: an
        # attached site C away and none within C both give C; gaps: none within C gives C).
        cap = ti.static(1 << (32 - self.config.C - shift))
        neg_E = ti.static(-self.config.E)
        sd = ti.static(1.0 / self.config.D**0.5)
        key = self.key[None]
        length = self.length[row]
        rate = self.rate[row]
        # Bit windows of old flags: bit 31 of `cur` is site i itself and bit 30-k is site
        # i+1+k (k < C), so `cur << 1` is the right-hand window; bit 31-k of `left` is site
        # i-1-k. One flag load per site: the one entering `cur` on the far right.
        left = ti.u32(0)
        cur = ti.u32(0)
        for k in ti.static(range(C)):
            left |= ti.cast(self.s_flags[d, i0 - 1 - k], ti.u32) << ti.u32(31 - k)
        for k in ti.static(range(C + 1)):
            cur |= ti.cast(self.s_flags[d, i0 + k], ti.u32) << ti.u32(31 - k)
        count = 0
        sa_sum = 0.0
        q = q0
        chain_hi = chain_lo + m
        pair = q >> 1
        z = counter_hash(key, step, STREAM_DECIDE, pair)
        # three stretches: the left ghost sites, the domain's own (summed), the right ghosts
        for part in ti.static(range(3)):
            lo_i, hi_i = i0, own0
            if ti.static(part == 1):
                lo_i, hi_i = own0, own1
            if ti.static(part == 2):
                lo_i, hi_i = own1, i1
            for i in range(lo_i, hi_i):
                old = ti.cast(cur >> ti.u32(31), ti.i32)
                # k = max(0, min(i, C) + min(j, C) - C) of the attachment table
                clz2 = (ti.math.clz(left | ti.u32(cap))
                        + ti.math.clz((cur << ti.u32(1)) | ti.u32(cap)))
                p_on = self.p_att[row, ti.cast(clz2, ti.i32)]  # scaled by 2^32
                a = self.s_anchor[d, i]
                h = rate * self.s_boltz[d, i]  # 2^32 dt·g(x) with x = a + L at the step's end
                # one 64-bit hash serves the sites 2k (high half) and 2k+1 (low half)
                if q >> 1 != pair:
                    pair = q >> 1
                    z = counter_hash(key, step, STREAM_DECIDE, pair)
                half = z >> ti.u64(32) if q & 1 == 0 else z & ti.u64(0xFFFFFFFF)
                # half < 2^32: the signed conversion is exact and one instruction; u = 2^32 U
                # with U the uniform of the NumPy twin, and the thresholds are scaled alike
                u = ti.cast(ti.cast(half, ti.i64), ti.f64)
                flip = u < (h if old == 1 else p_on)
                # detach exactly with probability 1 - exp(-h), which lies in (h - h²/2, h)
                if flip and old == 1 and u >= h - (0.5 * TWO_M32) * h * h:
                    flip = u * TWO_M32 < 1.0 - ti.exp(-h * TWO_M32)
                new = old ^ ti.cast(flip, ti.i32)
                if flip and old == 0:  # attach with strain x ~ N(0, 1/D)
                    w = counter_hash(key, step, STREAM_STRAIN, q)
                    u1 = (ti.cast(ti.cast(w & ti.u64(0xFFFFFFFF), ti.i64), ti.f64) + 1.0) \
                        * TWO_M32
                    u2 = ti.cast(ti.cast(w >> ti.u64(32), ti.i64), ti.f64) * TWO_M32
                    x = sd * ti.sqrt(-2.0 * ti.log(u1)) * ti.cos(6.283185307179586 * u2)
                    a = x - length
                    self.s_anchor[d, i] = a
                    self.s_boltz[d, i] = ti.exp(neg_E * a)
                self.s_flags[d, i] = ti.cast(new, ti.u8)
                if ti.static(part == 1):
                    count += new
                    sa_sum += a if new == 1 else 0.0
                # slide the windows to site i + 1
                far = ti.cast(self.s_flags[d, i + 1 + C], ti.u32)
                cur = (cur << ti.u32(1)) | (far << ti.u32(31 - C))
                left = ((left >> ti.u32(1)) | (ti.cast(old, ti.u32) << ti.u32(31))) \
                    & ti.u32(mask)
                q += 1
                if q == chain_hi:
                    q = chain_lo
        self.partial[s, d, 0] = ti.cast(count, ti.f64)
        self.partial[s, d, 1] = sa_sum


@ti.data_oriented
class ScalingProbe:
    """A trivial kernel with ``advance``'s task layout: one task per domain, each a chain of
    ``rounds`` hashes in registers, no memory traffic. Its speed-up from 1 to T threads is
    what the machine gives T busy threads (hypervisor steal, shared cores), so a kernel that
    scales less than the probe is limited by itself, not by the machine."""

    def __init__(self, tasks: int):
        self.tasks = tasks
        self.out = ti.field(ti.u64, shape=tasks)

    @ti.kernel
    def run(self, rounds: ti.i32):
        for item in range(self.tasks * CHUNK):
            if item % CHUNK == 0:
                t = item // CHUNK
                z = ti.cast(t, ti.u64)
                for _ in range(rounds):
                    z = mix64(z + ti.u64(GOLDEN))
                self.out[t] = z
