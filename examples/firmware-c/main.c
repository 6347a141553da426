/* C firmware example of the sbw C ABI on a Cortex-M4F (qemu mps2-an386).
 *
 * For each controller of sbw.h (open loop, torque, position, switchable;
 * float) and the limit-cycle monitor: init from the rig preset, N control
 * periods over a deterministic measurement sequence, a checksum of the
 * commands' bit patterns, and the stack depth of init and of step
 * measured by painting. scripts/firmware_c.sh compares the checksums with
 * the host's (crates/sbw-ffi/examples/firmware_checksum.rs, the Rust API)
 * and counts the instructions of each step call in qemu's execution trace.
 *
 * The sequence uses only exact float operations (small integers scaled by
 * powers of two, one rounding per sum), so the host reproduces it bit for
 * bit. */
#include <stdint.h>
#include <string.h>

#include "sbw.h"
#include "semihost.h"

#define N 2000u

/* ---- the measurement sequence (mirrored in firmware_checksum.rs) ------ */

static uint32_t lcg;

static float noise(void) {
    lcg = lcg * 1664525u + 1013904223u;
    return (float)((int32_t)(lcg >> 8) - 8388608) * 0x1p-23f; /* [-1, 1) */
}

/* A triangle of period 1250 samples around 0, in [-312, 313]. */
static int32_t tri(uint32_t k) {
    uint32_t p = k % 1250u;
    return (int32_t)(p < 625u ? p : 1250u - p) - 312;
}

static float theta_mot[N], m_tb[N];

static void make_sequence(void) {
    lcg = 18u;
    for (uint32_t k = 0; k < N; k++) {
        float a = (float)tri(k) * 0x1p-10f; /* ±0.3 rad */
        float b = noise() * 0x1p-12f;
        theta_mot[k] = a + b;
        float c = (float)tri(k + 200u) * 0x1p-7f; /* ±2.4 Nm */
        float d = noise() * 0x1p-5f;
        m_tb[k] = c + d;
    }
}

/* Word-wise FNV-1a over the commands' bit patterns. */
static uint32_t fnv(uint32_t h, float u) {
    uint32_t bits;
    memcpy(&bits, &u, sizeof bits);
    return (h ^ bits) * 16777619u;
}
#define FNV_SEED 2166136261u

/* ---- stack painting --------------------------------------------------- */

extern uint32_t _stack_limit;
#define PAINT 0xA5A5A5A5u

static inline uint32_t sp(void) {
    uint32_t v;
    __asm__ volatile("mov %0, sp" : "=r"(v));
    return v;
}

/* Paint from the stack limit up to just below the caller's frame. */
static __attribute__((noinline)) uint32_t paint(void) {
    uint32_t top = sp() - 64u;
    for (volatile uint32_t *p = &_stack_limit; (uint32_t)p < top; p++) *p = PAINT;
    return top + 64u; /* the SP of this call: the reference of the depth */
}

/* Bytes below `ref` that were written since paint(). */
static __attribute__((noinline)) uint32_t depth(uint32_t ref) {
    volatile uint32_t *p = &_stack_limit;
    while (*p == PAINT) p++;
    return ref - (uint32_t)p;
}

/* ---- the cross-check of the instruction count ------------------------ */

/* A loop of known length: `subs` and `bne` per iteration, then `bx lr`,
 * 2 n + 1 instructions from entry to return (the script reads the loop
 * from the disassembly and requires the trace to count exactly that). */
__attribute__((naked, noinline)) void calib_loop(uint32_t n) {
    (void)n;
    __asm__ volatile("1: subs r0, r0, #1\n\tbne 1b\n\tbx lr\n");
}

/* ---- the controllers -------------------------------------------------- */

static SbwOpenLoopF32 ol;
static SbwTorqueF32 tq;
static SbwPositionF32 pos;
static SbwSwitchableF32 sw;
static SbwLimitCycleF32 lc;
static SbwParams params;
static SbwLimits limits;

static int failed = 0;

static void report(const char *what, const char *name, uint32_t v, int hex) {
    sh_puts(what);
    sh_puts(" ");
    sh_puts(name);
    sh_puts(" ");
    if (hex) sh_put_hex32(v); else sh_put_u32(v);
    sh_puts("\n");
}

static void expect_ok(SbwStatus s, const char *what) {
    if (s != SBW_STATUS_OK) {
        sh_puts("ERROR: ");
        sh_puts(what);
        sh_puts(" returned status ");
        sh_put_u32(s);
        sh_puts("\n");
        failed = 1;
    }
}

/* The switchable controller's schedule (SbwKind per block of 500). */
static const uint32_t SCHEDULE[4] = {SBW_KIND_TORQUE, SBW_KIND_POSITION, SBW_KIND_OPEN_LOOP,
                                     SBW_KIND_TORQUE};

#define RUN(NAME, INIT, STEP)                                             \
    do {                                                                  \
        uint32_t ref = paint();                                           \
        expect_ok(INIT, NAME " init");                                    \
        report("stack-init", NAME, depth(ref), 0);                        \
        uint32_t h = FNV_SEED;                                            \
        ref = paint();                                                    \
        for (uint32_t k = 0; k < N; k++) {                                \
            float u = 0.0f;                                               \
            expect_ok(STEP, NAME " step");                                \
            h = fnv(h, u);                                                \
        }                                                                 \
        report("stack-step", NAME, depth(ref), 0);                        \
        report("checksum", NAME, h, 1);                                   \
    } while (0)

int main(void) {
    make_sequence();
    expect_ok(sbw_params_rig(&params), "sbw_params_rig");
    expect_ok(sbw_limits_default(&limits), "sbw_limits_default");
    calib_loop(1000u);

    RUN("open_loop", sbw_open_loop_f32_init(&ol, sizeof ol, &params, &limits, NULL),
        sbw_open_loop_f32_step(&ol, theta_mot[k], m_tb[k], &u));
    RUN("torque", sbw_torque_f32_init(&tq, sizeof tq, &params, &limits, NULL),
        sbw_torque_f32_step(&tq, theta_mot[k], m_tb[k], &u));
    RUN("position", sbw_position_f32_init(&pos, sizeof pos, &params, &limits, NULL),
        sbw_position_f32_step(&pos, theta_mot[k], m_tb[k], &u));
    RUN("switchable",
        sbw_switchable_f32_init(&sw, sizeof sw, &params, &limits, SCHEDULE[0], NULL),
        (k % 500u == 0u && k > 0u
             ? sbw_switchable_f32_switch(&sw, SCHEDULE[k / 500u], theta_mot[k], m_tb[k])
             : SBW_STATUS_OK) == SBW_STATUS_OK
            ? sbw_switchable_f32_step(&sw, theta_mot[k], m_tb[k], &u)
            : SBW_STATUS_FAULT_LATCHED);

    /* The monitor on the motor torque m_tb and a command that turns into a
     * 100 Hz ±7.5 Nm square wave at k = 1000 (a limit cycle): the checksum
     * covers the status of every period. */
    SbwLimitCycleConfig cfg;
    expect_ok(sbw_limit_cycle_config_default(&cfg), "sbw_limit_cycle_config_default");
    {
        uint32_t ref = paint();
        expect_ok(sbw_limit_cycle_f32_init(&lc, sizeof lc, &cfg, params.ts, NULL), "lc init");
        report("stack-init", "limit_cycle", depth(ref), 0);
        uint32_t h = FNV_SEED;
        ref = paint();
        for (uint32_t k = 0; k < N; k++) {
            float cmd = k < 1000u ? m_tb[k] : ((k / 5u) % 2u ? -7.5f : 7.5f);
            SbwStatus s = sbw_limit_cycle_f32_observe(&lc, cmd, m_tb[k]);
            h = fnv(h, (float)s);
        }
        report("stack-step", "limit_cycle", depth(ref), 0);
        report("checksum", "limit_cycle", h, 1);
    }
    sh_puts(failed ? "firmware-c: FAILED\n" : "firmware-c: done\n");
    return failed;
}
