"""Taichi kernel of the Walcott (2014) crossbridge ensemble: one fused, synchronous step.

The lattice is ``n`` sites split into periodic chains of ``chain`` sites (one ring of all
``n`` sites when ``chain == 0``). Site ``q`` holds one motor, attached (flag 1) or not.
An attached motor stores its *anchor* ``a = x - L``, so that its strain ``x = a + L(t)``
follows the imposed length exactly without a per-step write.

One call of ``step`` advances every motor from ``t_m`` to ``t_{m+1}``:

1. the strain of an attached motor is taken at the end of the step, ``x = a + L_{m+1}``
   (the length change of the step is applied *before* the transitions);
2. transitions are decided from the flags at the start of the step (double buffer:
   read ``flags[parity]``, write ``flags[1 - parity]``), so no motor sees a neighbour's
   update of the same step and the result does not depend on scheduling;
3. a detached motor attaches with probability ``p_att[slot, k]``, tabulated by the host
   for the step (``k = max(0, min(i, C) + min(j, C) - C)``: β = ε^{k/C} is the Methods'
   five cases in one formula); its strain is drawn from N(0, 1/D) by Box-Muller; an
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
``index = site``. The NumPy twin (``hybridloop._crossbridge_numpy``) uses the same streams
bit for bit.

Neighbour distances come from two 32-bit windows of old flags that slide with the site
(nearest neighbour in the top bit, distance = count of leading zeros + 1), so each site
costs O(1) whatever C. Work is split into segments of ``SEGMENT`` sites that each start
their windows afresh; the segmentation is fixed, so the partial sums are too.
"""

from dataclasses import dataclass

import taichi as ti

GOLDEN = 0x9E3779B97F4A7C15
MIX1 = 0xBF58476D1CE4E5B9
MIX2 = 0x94D049BB133111EB
TWO_M32 = 2.0**-32
SEGMENT = 64  # sites per parallel work unit (fixed: independent of the thread count)
STREAM_DECIDE, STREAM_STRAIN = 0, 1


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
    def segments_per_chain(self) -> int:
        return max(1, -(-self.chain_length // SEGMENT))

    @property
    def segments(self) -> int:
        return (self.n // self.chain_length) * self.segments_per_chain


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
    """State fields and the fused step of one ensemble. Taichi must be initialised first.

    ``flags`` is stored per chain with a halo of C sites at each end (copies of the
    sites at the other end of the periodic chain), so the step reads neighbours without
    wrapping arithmetic; the step writes the halo copy of a chain's first and last C sites
    together with the site.
    """

    def __init__(self, config: KernelConfig):
        if config.n % config.chain_length or config.chain_length < 2 * config.C + 2:
            raise ValueError("n must be a multiple of chain, and chains longer than 2C+1")
        if (config.n // config.chain_length) % config.groups:
            raise ValueError("the chains must split evenly into the groups")
        if not 1 <= config.C <= 30:
            raise ValueError("C must lie in 1..30 (the neighbour windows are 32-bit words)")
        self.config = config
        cfg = config
        self.stride = cfg.chain_length + 2 * cfg.C
        self.chains = cfg.n // cfg.chain_length
        self.flags = ti.field(ti.u8, shape=(2, self.chains * self.stride))
        self.anchor = ti.field(ti.f64, shape=cfg.n)  # a = x - L of attached motors
        self.boltz = ti.field(ti.f64, shape=cfg.n)  # exp(-E a), so dt·g(x) = rate·boltz
        self.partial = ti.field(ti.f64, shape=(cfg.segments, 2))
        self.p_att = ti.field(ti.f64, shape=(cfg.block, cfg.C + 1))
        self.length = ti.field(ti.f64, shape=cfg.block)  # L at the end of each step
        self.rate = ti.field(ti.f64, shape=cfg.block)  # (dt/K) exp(-E (1 + L)) per step
        # Σ s, Σ s·a of each group after each step
        self.obs = ti.field(ti.f64, shape=(cfg.block, cfg.groups, 2))
        self.key = ti.field(ti.u64, shape=())

    @ti.func
    def _padded(self, q: ti.i32) -> ti.i32:
        """Index in ``flags`` of site ``q``."""
        m = ti.static(self.config.chain_length)
        return q + (q // m) * ti.static(2 * self.config.C) + ti.static(self.config.C)

    @ti.kernel
    def load_flags(self, parity: ti.i32, source: ti.types.ndarray(dtype=ti.u8, ndim=1)):
        for q in range(self.config.n):
            self.flags[parity, self._padded(q)] = source[q]
        self._halo(parity)

    @ti.kernel
    def store_flags(self, parity: ti.i32, target: ti.types.ndarray(dtype=ti.u8, ndim=1)):
        for q in range(self.config.n):
            target[q] = self.flags[parity, self._padded(q)]

    @ti.func
    def _halo(self, parity: ti.i32):
        C = ti.static(self.config.C)
        m = ti.static(self.config.chain_length)
        for c, d in ti.ndrange(self.chains, C):
            base = c * self.stride
            self.flags[parity, base + d] = self.flags[parity, base + m + d]
            self.flags[parity, base + C + m + d] = self.flags[parity, base + C + d]

    @ti.kernel
    def step(self, step: ti.i64, slot: ti.i32, parity: ti.i32):
        C = ti.static(self.config.C)
        m = ti.static(self.config.chain_length)
        spc = ti.static(self.config.segments_per_chain)
        shift = ti.static(1 if self.config.gaps else 0)
        none = ti.static(self.config.C + 1)
        low_bit = ti.static(32 - self.config.C)  # windows hold C flags in their top bits
        mask = ti.static(((1 << self.config.C) - 1) << (32 - self.config.C))
        neg_E = ti.static(-self.config.E)
        sd = ti.static(1.0 / self.config.D**0.5)
        for g in range(self.config.segments):
            # per-step values are read inside the parallel body so they live in registers
            par = parity
            row = slot
            key = self.key[None]
            length = self.length[row]
            rate = self.rate[row]
            chain = g // spc
            lo = chain * m + (g % spc) * SEGMENT
            hi = ti.min(lo + SEGMENT, chain * m + m)
            off = chain * ti.static(2 * self.config.C) + C  # padded index = q + off
            # Bit windows of old flags, nearest site in the top bit: bit 31-k of `left`
            # is site q-1-k and bit 31-k of `right` is site q+1+k (k < C), so the
            # distance to the nearest attached site is clz + 1 (clz(0) = 32: none).
            left = ti.u32(0)
            right = ti.u32(0)
            for d in ti.static(range(C)):
                fl = ti.cast(self.flags[par, lo + off - 1 - d], ti.u32)
                fr = ti.cast(self.flags[par, lo + off + 1 + d], ti.u32)
                left |= fl << ti.u32(31 - d)
                right |= fr << ti.u32(31 - d)
            count = 0
            sa_sum = 0.0
            z = counter_hash(key, step, STREAM_DECIDE, lo >> 1)
            for q in range(lo, hi):
                old = ti.cast(self.flags[par, q + off], ti.i32)
                i = ti.min(ti.min(ti.cast(ti.math.clz(left), ti.i32) + 1, none) - shift, C)
                j = ti.min(ti.min(ti.cast(ti.math.clz(right), ti.i32) + 1, none) - shift, C)
                p_on = self.p_att[row, ti.max(0, i + j - C)]
                a = self.anchor[q]
                h = rate * self.boltz[q]  # dt·g(x) with x = a + L at the end of the step
                # one 64-bit hash serves the sites 2k (high half) and 2k+1 (low half)
                if q & 1 == 0:
                    z = counter_hash(key, step, STREAM_DECIDE, q >> 1)
                half = z >> ti.u64(32) if q & 1 == 0 else z & ti.u64(0xFFFFFFFF)
                u = ti.cast(half, ti.f64) * TWO_M32
                flip = u < (h if old == 1 else p_on)
                # detach exactly with probability 1 - exp(-h), which lies in (h - h²/2, h)
                if flip and old == 1 and u >= h - 0.5 * h * h:
                    flip = u < 1.0 - ti.exp(-h)
                new = old ^ ti.cast(flip, ti.i32)
                if flip and old == 0:  # attach with strain x ~ N(0, 1/D)
                    w = counter_hash(key, step, STREAM_STRAIN, q)
                    u1 = (ti.cast(w & ti.u64(0xFFFFFFFF), ti.f64) + 1.0) * TWO_M32
                    u2 = ti.cast(w >> ti.u64(32), ti.f64) * TWO_M32
                    x = sd * ti.sqrt(-2.0 * ti.log(u1)) * ti.cos(6.283185307179586 * u2)
                    a = x - length
                    self.anchor[q] = a
                    self.boltz[q] = ti.exp(neg_E * a)
                self.flags[1 - par, q + off] = ti.cast(new, ti.u8)
                # the halo copies of the first and last C sites of the chain
                r = q - chain * m
                if r < C:
                    self.flags[1 - par, q + off + m] = ti.cast(new, ti.u8)
                if r >= m - C:
                    self.flags[1 - par, q + off - m] = ti.cast(new, ti.u8)
                count += new
                sa_sum += a if new == 1 else 0.0
                # slide both windows to site q + 1
                far = ti.cast(self.flags[par, q + off + 1 + C], ti.u32)
                right = (right << ti.u32(1)) | (far << ti.u32(low_bit))
                left = ((left >> ti.u32(1)) | (ti.cast(old, ti.u32) << ti.u32(31))) \
                    & ti.u32(mask)
            self.partial[g, 0] = ti.cast(count, ti.f64)
            self.partial[g, 1] = sa_sum
        for _ in range(1):  # serial: a fixed summation order
            per_group = ti.static(self.config.segments // self.config.groups)
            for grp in range(self.config.groups):
                s_tot = 0.0
                sa_tot = 0.0
                for g in range(grp * per_group, (grp + 1) * per_group):
                    s_tot += self.partial[g, 0]
                    sa_tot += self.partial[g, 1]
                self.obs[slot, grp, 0] = s_tot
                self.obs[slot, grp, 1] = sa_tot
