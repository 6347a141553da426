/* Host C test of the sbw C ABI (driven by crates/sbw-ffi/tests/c_abi.rs).
 *
 * 1. Steps every controller (open loop, torque, position, switchable;
 *    float and double) and the limit-cycle monitor over the recorded
 *    sequence in the vectors file and requires every command to have the
 *    bit pattern the Rust API produced (the generator: c_abi.rs).
 * 2. Checks every error code on bad input: NULL, misaligned or too small
 *    storage, uninitialised or wrong-type storage, bad enum values, and
 *    each kind of bad parameter with the field it names.
 *
 * Usage: test_sbw VECTORS.txt. Exit status 0 when everything passed. */
#include "sbw.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static int failures = 0;

#define CHECK(cond, ...)                                                  \
    do {                                                                  \
        if (!(cond)) {                                                    \
            failures++;                                                   \
            fprintf(stderr, "FAIL %s:%d: ", __FILE__, __LINE__);          \
            fprintf(stderr, __VA_ARGS__);                                 \
            fputc('\n', stderr);                                          \
        }                                                                 \
    } while (0)

#define EXPECT_STATUS(call, want)                                         \
    do {                                                                  \
        SbwStatus got_ = (call);                                          \
        CHECK(got_ == (want), "%s: status %u, want %u (%s)", #call,       \
              (unsigned)got_, (unsigned)(want), #want);                   \
    } while (0)

static uint32_t f32_bits(float x) {
    uint32_t u;
    memcpy(&u, &x, sizeof u);
    return u;
}

static uint64_t f64_bits(double x) {
    uint64_t u;
    memcpy(&u, &x, sizeof u);
    return u;
}

static double from_bits64(uint64_t u) {
    double x;
    memcpy(&x, &u, sizeof x);
    return x;
}

/* ---- 1. the recorded sequence, bit for bit ---------------------------- */

static SbwOpenLoopF32 ol32;
static SbwTorqueF32 tq32;
static SbwPositionF32 pos32;
static SbwSwitchableF32 sw32;
static SbwLimitCycleF32 lc32;
static SbwOpenLoopF64 ol64;
static SbwTorqueF64 tq64;
static SbwPositionF64 pos64;
static SbwSwitchableF64 sw64;
static SbwLimitCycleF64 lc64;

static long compare_sequence(const char *path) {
    FILE *f = fopen(path, "r");
    if (!f) {
        fprintf(stderr, "cannot open %s\n", path);
        exit(2);
    }
    unsigned n, reset_at, initial, nsw;
    if (fscanf(f, "n %u reset %u initial %u switches %u", &n, &reset_at, &initial, &nsw) != 4) {
        fprintf(stderr, "bad header in %s\n", path);
        exit(2);
    }
    unsigned sw_at[16], sw_kind[16];
    for (unsigned i = 0; i < nsw && i < 16; i++) {
        if (fscanf(f, "%u %u", &sw_at[i], &sw_kind[i]) != 2) exit(2);
    }

    SbwParams p;
    SbwLimits l;
    SbwLimitCycleConfig lcc;
    EXPECT_STATUS(sbw_params_rig(&p), SBW_STATUS_OK);
    EXPECT_STATUS(sbw_limits_default(&l), SBW_STATUS_OK);
    EXPECT_STATUS(sbw_limit_cycle_config_default(&lcc), SBW_STATUS_OK);
    SbwField field = SBW_FIELD_OTHER;
    EXPECT_STATUS(sbw_open_loop_f32_init(&ol32, sizeof ol32, &p, &l, &field), SBW_STATUS_OK);
    CHECK(field == SBW_FIELD_NONE, "field %u after a good init", (unsigned)field);
    EXPECT_STATUS(sbw_torque_f32_init(&tq32, sizeof tq32, &p, &l, NULL), SBW_STATUS_OK);
    EXPECT_STATUS(sbw_position_f32_init(&pos32, sizeof pos32, &p, &l, NULL), SBW_STATUS_OK);
    EXPECT_STATUS(sbw_switchable_f32_init(&sw32, sizeof sw32, &p, &l, initial, NULL), SBW_STATUS_OK);
    EXPECT_STATUS(sbw_limit_cycle_f32_init(&lc32, sizeof lc32, &lcc, p.ts, NULL), SBW_STATUS_OK);
    EXPECT_STATUS(sbw_open_loop_f64_init(&ol64, sizeof ol64, &p, &l, NULL), SBW_STATUS_OK);
    EXPECT_STATUS(sbw_torque_f64_init(&tq64, sizeof tq64, &p, &l, NULL), SBW_STATUS_OK);
    EXPECT_STATUS(sbw_position_f64_init(&pos64, sizeof pos64, &p, &l, NULL), SBW_STATUS_OK);
    EXPECT_STATUS(sbw_switchable_f64_init(&sw64, sizeof sw64, &p, &l, initial, NULL), SBW_STATUS_OK);
    EXPECT_STATUS(sbw_limit_cycle_f64_init(&lc64, sizeof lc64, &lcc, p.ts, NULL), SBW_STATUS_OK);

    long compared = 0;
    int fault_seen = 0;
    for (unsigned k = 0; k < n; k++) {
        unsigned long long in[4], w64[4];
        unsigned w32[4], sws32, lcs32, sws64, lcs64;
        int got = fscanf(f, "%llx %llx %llx %llx %x %x %x %x %u %u %llx %llx %llx %llx %u %u",
                         &in[0], &in[1], &in[2], &in[3], &w32[0], &w32[1], &w32[2], &w32[3],
                         &sws32, &lcs32, &w64[0], &w64[1], &w64[2], &w64[3], &sws64, &lcs64);
        if (got != 16) {
            fprintf(stderr, "bad row %u in %s\n", k, path);
            exit(2);
        }
        double th = from_bits64(in[0]), mtb = from_bits64(in[1]);
        double lcu = from_bits64(in[2]), lcm = from_bits64(in[3]);
        float thf = (float)th, mtbf = (float)mtb;

        if (k == reset_at) {
            EXPECT_STATUS(sbw_open_loop_f32_reset(&ol32), SBW_STATUS_OK);
            EXPECT_STATUS(sbw_torque_f32_reset(&tq32), SBW_STATUS_OK);
            EXPECT_STATUS(sbw_position_f32_reset(&pos32), SBW_STATUS_OK);
            EXPECT_STATUS(sbw_switchable_f32_reset(&sw32), SBW_STATUS_OK);
            EXPECT_STATUS(sbw_limit_cycle_f32_reset(&lc32), SBW_STATUS_OK);
            EXPECT_STATUS(sbw_open_loop_f64_reset(&ol64), SBW_STATUS_OK);
            EXPECT_STATUS(sbw_torque_f64_reset(&tq64), SBW_STATUS_OK);
            EXPECT_STATUS(sbw_position_f64_reset(&pos64), SBW_STATUS_OK);
            EXPECT_STATUS(sbw_switchable_f64_reset(&sw64), SBW_STATUS_OK);
            EXPECT_STATUS(sbw_limit_cycle_f64_reset(&lc64), SBW_STATUS_OK);
            SbwFault fl;
            EXPECT_STATUS(sbw_torque_f32_fault(&tq32, &fl), SBW_STATUS_OK);
            CHECK(fl.signal == SBW_SIGNAL_NONE && fl.reason == SBW_FAULT_REASON_NONE,
                  "fault still latched after reset");
        }
        for (unsigned i = 0; i < nsw; i++) {
            if (sw_at[i] == k) {
                SbwStatus s32 = sbw_switchable_f32_switch(&sw32, sw_kind[i], thf, mtbf);
                SbwStatus s64 = sbw_switchable_f64_switch(&sw64, sw_kind[i], th, mtb);
                CHECK(s32 == sws32 && s64 == sws64, "switch at %u: %u/%u, want %u/%u", k,
                      (unsigned)s32, (unsigned)s64, sws32, sws64);
                uint32_t active;
                EXPECT_STATUS(sbw_switchable_f32_active(&sw32, &active), SBW_STATUS_OK);
                if (s32 == SBW_STATUS_OK) CHECK(active == sw_kind[i], "active %u", active);
            }
        }

        float c32[4];
        double c64[4];
        EXPECT_STATUS(sbw_open_loop_f32_step(&ol32, thf, mtbf, &c32[0]), SBW_STATUS_OK);
        EXPECT_STATUS(sbw_torque_f32_step(&tq32, thf, mtbf, &c32[1]), SBW_STATUS_OK);
        EXPECT_STATUS(sbw_position_f32_step(&pos32, thf, mtbf, &c32[2]), SBW_STATUS_OK);
        EXPECT_STATUS(sbw_switchable_f32_step(&sw32, thf, mtbf, &c32[3]), SBW_STATUS_OK);
        EXPECT_STATUS(sbw_open_loop_f64_step(&ol64, th, mtb, &c64[0]), SBW_STATUS_OK);
        EXPECT_STATUS(sbw_torque_f64_step(&tq64, th, mtb, &c64[1]), SBW_STATUS_OK);
        EXPECT_STATUS(sbw_position_f64_step(&pos64, th, mtb, &c64[2]), SBW_STATUS_OK);
        EXPECT_STATUS(sbw_switchable_f64_step(&sw64, th, mtb, &c64[3]), SBW_STATUS_OK);
        SbwStatus l32 = sbw_limit_cycle_f32_observe(&lc32, (float)lcu, (float)lcm);
        SbwStatus l64 = sbw_limit_cycle_f64_observe(&lc64, lcu, lcm);
        for (int i = 0; i < 4; i++) {
            CHECK(f32_bits(c32[i]) == w32[i], "sample %u f32 controller %d: %08x, Rust %08x", k,
                  i, (unsigned)f32_bits(c32[i]), w32[i]);
            CHECK(f64_bits(c64[i]) == w64[i], "sample %u f64 controller %d: %016llx, Rust %016llx",
                  k, i, (unsigned long long)f64_bits(c64[i]), w64[i]);
        }
        CHECK((unsigned)l32 == lcs32 && (unsigned)l64 == lcs64, "sample %u monitor %u/%u", k,
              (unsigned)l32, (unsigned)l64);
        compared += 10;

        /* The NaN sample: every controller names M_tb, non-finite. */
        SbwFault fl;
        EXPECT_STATUS(sbw_position_f64_fault(&pos64, &fl), SBW_STATUS_OK);
        if (fl.signal != SBW_SIGNAL_NONE && !fault_seen) {
            fault_seen = 1;
            CHECK(isnan(mtb), "fault at sample %u without a NaN", k);
            CHECK(fl.signal == SBW_SIGNAL_M_TB && fl.reason == SBW_FAULT_REASON_NON_FINITE,
                  "fault %u/%u", (unsigned)fl.signal, (unsigned)fl.reason);
            SbwFault f2;
            EXPECT_STATUS(sbw_switchable_f32_fault(&sw32, &f2), SBW_STATUS_OK);
            CHECK(f2.signal == SBW_SIGNAL_M_TB, "switchable fault %u", (unsigned)f2.signal);
        }
        if (lcs32 == SBW_STATUS_FAULT_LATCHED) {
            SbwFault f3;
            EXPECT_STATUS(sbw_limit_cycle_f32_fault(&lc32, &f3), SBW_STATUS_OK);
            CHECK(f3.signal == SBW_SIGNAL_COMMAND && f3.reason == SBW_FAULT_REASON_LIMIT_CYCLE,
                  "monitor fault %u/%u", (unsigned)f3.signal, (unsigned)f3.reason);
        }
    }
    CHECK(fault_seen, "the NaN sample latched no fault");
    fclose(f);
    return compared;
}

/* ---- 2. every error code ---------------------------------------------- */

/* A parameter mutation, the code it must give and the field it must name. */
typedef struct {
    const char *what;
    void (*mutate)(SbwParams *, SbwLimits *);
    SbwStatus status;
    SbwField field;
    const char *key;
} BadInput;

static void neg_j_mot(SbwParams *p, SbwLimits *l) { (void)l; p->j_mot = -0.004; }
static void neg_b_s(SbwParams *p, SbwLimits *l) { (void)l; p->b_s = -1.0; }
static void nan_ki(SbwParams *p, SbwLimits *l) { (void)l; p->torque_ki = NAN; }
static void inf_c_tb(SbwParams *p, SbwLimits *l) { (void)l; p->c_tb = INFINITY; }
static void neg_j_arm(SbwParams *p, SbwLimits *l) { (void)l; p->j_arm = -0.01; }
static void zero_ts(SbwParams *p, SbwLimits *l) { (void)l; p->ts = 0.0; }
static void neg_pos_kd(SbwParams *p, SbwLimits *l) { (void)l; p->position_kd = -2.0; }
static void bad_den(SbwParams *p, SbwLimits *l) { (void)l; p->ref_den[3] = -1.0; }
static void bad_num(SbwParams *p, SbwLimits *l) { (void)l; p->ref_num[1] = -1.0; }
static void fast_f(SbwParams *p, SbwLimits *l) { (void)l; p->ref_omega_f = 4000.0; }
static void bad_filter_kind(SbwParams *p, SbwLimits *l) { (void)l; p->filter_kind = 7; }
static void bad_filter_zeta(SbwParams *p, SbwLimits *l) { (void)l; p->filter_zeta = 0.0; }
static void zero_m_max(SbwParams *p, SbwLimits *l) { (void)p; l->m_max = 0.0; }
static void big_quantum(SbwParams *p, SbwLimits *l) { (void)p; l->quantum = 8.0; }
static void neg_rate(SbwParams *p, SbwLimits *l) { (void)p; l->rate_max = -1.0; }
static void nan_theta_max(SbwParams *p, SbwLimits *l) { (void)p; l->theta_max = NAN; }

static const BadInput BAD[] = {
    {"negative inertia", neg_j_mot, SBW_STATUS_NOT_POSITIVE, SBW_FIELD_J_MOT, "j_mot"},
    {"negative damping", neg_b_s, SBW_STATUS_NEGATIVE, SBW_FIELD_BS, "b_s"},
    {"NaN gain", nan_ki, SBW_STATUS_NOT_FINITE, SBW_FIELD_TORQUE_KI, "gains.torque.ki"},
    {"infinite stiffness", inf_c_tb, SBW_STATUS_NOT_FINITE, SBW_FIELD_C_TB, "c_tb"},
    {"negative arm inertia", neg_j_arm, SBW_STATUS_NEGATIVE, SBW_FIELD_J_ARM, "j_arm"},
    {"zero period", zero_ts, SBW_STATUS_NOT_POSITIVE, SBW_FIELD_TS, "ts"},
    {"negative K_d", neg_pos_kd, SBW_STATUS_NEGATIVE, SBW_FIELD_POSITION_KD, "gains.position.kd"},
    {"unstable G_ref", bad_den, SBW_STATUS_NOT_HURWITZ, SBW_FIELD_REFERENCE_DEN, "reference.den"},
    {"non-minimum-phase G_ref", bad_num, SBW_STATUS_NOT_MINIMUM_PHASE, SBW_FIELD_REFERENCE_NUM,
     "reference.num"},
    {"F above Nyquist", fast_f, SBW_STATUS_ABOVE_NYQUIST, SBW_FIELD_REFERENCE_OMEGA_F,
     "reference.omega_f"},
    {"unknown filter kind", bad_filter_kind, SBW_STATUS_BAD_ENUM, SBW_FIELD_TORQUE_FILTER_KIND,
     "gains.torque.filter.kind"},
    {"zero filter damping", bad_filter_zeta, SBW_STATUS_NOT_POSITIVE,
     SBW_FIELD_TORQUE_FILTER_ZETA, "gains.torque.filter.zeta"},
    {"zero m_max", zero_m_max, SBW_STATUS_BAD_LIMIT, SBW_FIELD_M_MAX, "m_max"},
    {"quantum above m_max", big_quantum, SBW_STATUS_QUANTUM_ABOVE_LIMIT, SBW_FIELD_QUANTUM,
     "quantum"},
    {"negative rate limit", neg_rate, SBW_STATUS_BAD_LIMIT, SBW_FIELD_RATE_MAX, "rate_max"},
    {"NaN theta_max", nan_theta_max, SBW_STATUS_BAD_LIMIT, SBW_FIELD_THETA_MAX, "theta_max"},
};

static void check_error_codes(void) {
    SbwParams good;
    SbwLimits lim;
    EXPECT_STATUS(sbw_params_rig(&good), SBW_STATUS_OK);
    EXPECT_STATUS(sbw_limits_default(&lim), SBW_STATUS_OK);
    SbwField field;
    EXPECT_STATUS(sbw_validate(&good, &lim, &field), SBW_STATUS_OK);
    EXPECT_STATUS(sbw_params_start(&good), SBW_STATUS_OK);
    EXPECT_STATUS(sbw_validate(&good, &lim, NULL), SBW_STATUS_OK);
    EXPECT_STATUS(sbw_params_chugh2018(&good), SBW_STATUS_OK);
    EXPECT_STATUS(sbw_validate(&good, &lim, NULL), SBW_STATUS_OK);
    EXPECT_STATUS(sbw_params_rig(&good), SBW_STATUS_OK);

    /* Each bad parameter, through sbw_validate and through every init. */
    for (size_t i = 0; i < sizeof BAD / sizeof BAD[0]; i++) {
        SbwParams p = good;
        SbwLimits l = lim;
        BAD[i].mutate(&p, &l);
        field = SBW_FIELD_NONE;
        SbwStatus s = sbw_validate(&p, &l, &field);
        CHECK(s == BAD[i].status && field == BAD[i].field, "%s: status %u field %u, want %u %u",
              BAD[i].what, (unsigned)s, (unsigned)field, (unsigned)BAD[i].status,
              (unsigned)BAD[i].field);
        CHECK(strcmp(sbw_field_name(field), BAD[i].key) == 0, "%s: field name %s, want %s",
              BAD[i].what, sbw_field_name(field), BAD[i].key);
        SbwField f1 = SBW_FIELD_NONE, f2 = SBW_FIELD_NONE, f3 = SBW_FIELD_NONE,
                 f4 = SBW_FIELD_NONE, f5 = SBW_FIELD_NONE;
        CHECK(sbw_open_loop_f32_init(&ol32, sizeof ol32, &p, &l, &f1) == BAD[i].status &&
                  f1 == BAD[i].field, "%s: open-loop init", BAD[i].what);
        CHECK(sbw_torque_f32_init(&tq32, sizeof tq32, &p, &l, &f2) == BAD[i].status &&
                  f2 == BAD[i].field, "%s: torque init", BAD[i].what);
        CHECK(sbw_position_f32_init(&pos32, sizeof pos32, &p, &l, &f3) == BAD[i].status &&
                  f3 == BAD[i].field, "%s: position init", BAD[i].what);
        CHECK(sbw_switchable_f32_init(&sw32, sizeof sw32, &p, &l, SBW_KIND_TORQUE, &f4) ==
                      BAD[i].status && f4 == BAD[i].field, "%s: switchable init", BAD[i].what);
        CHECK(sbw_torque_f64_init(&tq64, sizeof tq64, &p, &l, &f5) == BAD[i].status &&
                  f5 == BAD[i].field, "%s: torque f64 init", BAD[i].what);
        /* A failed init leaves the storage uninitialised. */
        float u;
        EXPECT_STATUS(sbw_torque_f32_step(&tq32, 0.0f, 0.0f, &u), SBW_STATUS_NOT_INITIALISED);
    }

    /* NULL pointers. */
    EXPECT_STATUS(sbw_validate(NULL, &lim, NULL), SBW_STATUS_NULL_POINTER);
    EXPECT_STATUS(sbw_validate(&good, NULL, NULL), SBW_STATUS_NULL_POINTER);
    EXPECT_STATUS(sbw_params_rig(NULL), SBW_STATUS_NULL_POINTER);
    EXPECT_STATUS(sbw_limits_default(NULL), SBW_STATUS_NULL_POINTER);
    EXPECT_STATUS(sbw_torque_f32_init(NULL, sizeof tq32, &good, &lim, NULL),
                  SBW_STATUS_NULL_POINTER);
    EXPECT_STATUS(sbw_torque_f32_init(&tq32, sizeof tq32, NULL, &lim, NULL),
                  SBW_STATUS_NULL_POINTER);
    EXPECT_STATUS(sbw_torque_f32_init(&tq32, sizeof tq32, &good, &lim, NULL), SBW_STATUS_OK);
    float u = 0.0f;
    EXPECT_STATUS(sbw_torque_f32_step(NULL, 0.0f, 0.0f, &u), SBW_STATUS_NULL_POINTER);
    EXPECT_STATUS(sbw_torque_f32_step(&tq32, 0.0f, 0.0f, NULL), SBW_STATUS_NULL_POINTER);
    EXPECT_STATUS(sbw_torque_f32_reset(NULL), SBW_STATUS_NULL_POINTER);
    EXPECT_STATUS(sbw_torque_f32_fault(&tq32, NULL), SBW_STATUS_NULL_POINTER);
    EXPECT_STATUS(sbw_switchable_f32_active(NULL, NULL), SBW_STATUS_NULL_POINTER);
    EXPECT_STATUS(sbw_limit_cycle_f32_init(&lc32, sizeof lc32, NULL, 1e-3, NULL),
                  SBW_STATUS_NULL_POINTER);
    EXPECT_STATUS(sbw_limit_cycle_f32_observe(NULL, 0.0f, 0.0f), SBW_STATUS_NULL_POINTER);

    /* Misaligned and too-small storage. */
    static union {
        uint64_t align;
        unsigned char bytes[SBW_SWITCHABLE_F64_SIZE + 16];
    } raw;
    SbwTorqueF32 *odd = (SbwTorqueF32 *)(void *)(raw.bytes + 4);
    EXPECT_STATUS(sbw_torque_f32_init(odd, SBW_TORQUE_F32_SIZE, &good, &lim, NULL),
                  SBW_STATUS_MISALIGNED);
    EXPECT_STATUS(sbw_torque_f32_step(odd, 0.0f, 0.0f, &u), SBW_STATUS_MISALIGNED);
    EXPECT_STATUS(sbw_switchable_f64_init((SbwSwitchableF64 *)(void *)(raw.bytes + 1),
                                          SBW_SWITCHABLE_F64_SIZE, &good, &lim, 0, NULL),
                  SBW_STATUS_MISALIGNED);
    EXPECT_STATUS(sbw_torque_f32_init(&tq32, 16, &good, &lim, NULL), SBW_STATUS_STORAGE_TOO_SMALL);
    EXPECT_STATUS(sbw_limit_cycle_f32_init(&lc32, 8, NULL, 1e-3, NULL),
                  SBW_STATUS_STORAGE_TOO_SMALL);
    field = SBW_FIELD_OTHER;
    EXPECT_STATUS(sbw_position_f32_init(&pos32, 0, &good, &lim, &field),
                  SBW_STATUS_STORAGE_TOO_SMALL);
    CHECK(field == SBW_FIELD_NONE, "a storage error names no field");

    /* A step that cannot deliver its command (NULL or misaligned output)
     * does not advance the controller: it stays bit-identical to a twin. */
    {
        static SbwTorqueF32 a, b;
        EXPECT_STATUS(sbw_torque_f32_init(&a, sizeof a, &good, &lim, NULL), SBW_STATUS_OK);
        EXPECT_STATUS(sbw_torque_f32_init(&b, sizeof b, &good, &lim, NULL), SBW_STATUS_OK);
        float ua, ub;
        EXPECT_STATUS(sbw_torque_f32_step(&a, 0.1f, 0.5f, &ua), SBW_STATUS_OK);
        EXPECT_STATUS(sbw_torque_f32_step(&b, 0.1f, 0.5f, &ub), SBW_STATUS_OK);
        EXPECT_STATUS(sbw_torque_f32_step(&a, 0.2f, 0.7f, NULL), SBW_STATUS_NULL_POINTER);
        EXPECT_STATUS(sbw_torque_f32_step(&a, 0.2f, 0.7f, (float *)(void *)(raw.bytes + 1)),
                      SBW_STATUS_MISALIGNED);
        EXPECT_STATUS(sbw_torque_f32_step(&a, 0.3f, 0.9f, &ua), SBW_STATUS_OK);
        EXPECT_STATUS(sbw_torque_f32_step(&b, 0.3f, 0.9f, &ub), SBW_STATUS_OK);
        CHECK(f32_bits(ua) == f32_bits(ub) && ua != 0.0f, "a refused step advanced the state");
    }

    /* Uninitialised storage, and a block of one type given to another. */
    static SbwPositionF32 zeroed;
    EXPECT_STATUS(sbw_position_f32_step(&zeroed, 0.0f, 0.0f, &u), SBW_STATUS_NOT_INITIALISED);
    EXPECT_STATUS(sbw_torque_f32_init(&tq32, sizeof tq32, &good, &lim, NULL), SBW_STATUS_OK);
    EXPECT_STATUS(sbw_position_f32_step((SbwPositionF32 *)(void *)&tq32, 0.0f, 0.0f, &u),
                  SBW_STATUS_NOT_INITIALISED);
    EXPECT_STATUS(sbw_torque_f64_step((SbwTorqueF64 *)(void *)&tq32, 0.0, 0.0, NULL),
                  SBW_STATUS_NOT_INITIALISED);

    /* Bad enum values: initial kind, switch kind. */
    field = SBW_FIELD_NONE;
    EXPECT_STATUS(sbw_switchable_f32_init(&sw32, sizeof sw32, &good, &lim, 9, &field),
                  SBW_STATUS_BAD_ENUM);
    CHECK(field == SBW_FIELD_KIND && strcmp(sbw_field_name(field), "kind") == 0, "kind field");
    EXPECT_STATUS(sbw_switchable_f32_init(&sw32, sizeof sw32, &good, &lim, SBW_KIND_POSITION, NULL),
                  SBW_STATUS_OK);
    EXPECT_STATUS(sbw_switchable_f32_switch(&sw32, 3, 0.0f, 0.0f), SBW_STATUS_BAD_ENUM);
    uint32_t active = 99;
    EXPECT_STATUS(sbw_switchable_f32_active(&sw32, &active), SBW_STATUS_OK);
    CHECK(active == SBW_KIND_POSITION, "a refused switch changed the kind to %u", active);

    /* A latched fault refuses a switch; reset clears it. */
    EXPECT_STATUS(sbw_switchable_f32_step(&sw32, 100.0f, 0.0f, &u), SBW_STATUS_OK);
    SbwFault fl;
    EXPECT_STATUS(sbw_switchable_f32_fault(&sw32, &fl), SBW_STATUS_OK);
    CHECK(fl.signal == SBW_SIGNAL_THETA_MOT && fl.reason == SBW_FAULT_REASON_OUT_OF_RANGE,
          "out-of-range theta: %u/%u", (unsigned)fl.signal, (unsigned)fl.reason);
    EXPECT_STATUS(sbw_switchable_f32_switch(&sw32, SBW_KIND_TORQUE, 0.0f, 0.0f),
                  SBW_STATUS_FAULT_LATCHED);
    EXPECT_STATUS(sbw_switchable_f32_reset(&sw32), SBW_STATUS_OK);
    EXPECT_STATUS(sbw_switchable_f32_switch(&sw32, SBW_KIND_TORQUE, 0.0f, 0.0f), SBW_STATUS_OK);

    /* Limit-cycle settings. */
    SbwLimitCycleConfig c;
    EXPECT_STATUS(sbw_limit_cycle_config_default(&c), SBW_STATUS_OK);
    c.corner_hz = 1000.0;
    field = SBW_FIELD_NONE;
    EXPECT_STATUS(sbw_limit_cycle_f32_init(&lc32, sizeof lc32, &c, 1e-3, &field),
                  SBW_STATUS_BAD_SAFETY);
    CHECK(field == SBW_FIELD_LIMIT_CYCLE_CORNER_HZ, "corner field %u", (unsigned)field);
    EXPECT_STATUS(sbw_limit_cycle_config_default(&c), SBW_STATUS_OK);
    c.hold = -1.0;
    EXPECT_STATUS(sbw_limit_cycle_f64_init(&lc64, sizeof lc64, &c, 1e-3, &field),
                  SBW_STATUS_BAD_SAFETY);
    CHECK(field == SBW_FIELD_LIMIT_CYCLE_HOLD, "hold field %u", (unsigned)field);
    EXPECT_STATUS(sbw_limit_cycle_config_default(&c), SBW_STATUS_OK);
    EXPECT_STATUS(sbw_limit_cycle_f32_init(&lc32, sizeof lc32, &c, 0.0, &field),
                  SBW_STATUS_BAD_LIMIT);
    CHECK(field == SBW_FIELD_TS, "ts field %u", (unsigned)field);

    /* Field names: in range, and an out-of-range value is "?". */
    CHECK(strcmp(sbw_field_name(SBW_FIELD_J_MOT), "j_mot") == 0, "j_mot name");
    CHECK(strcmp(sbw_field_name(SBW_FIELD_NONE), "") == 0, "none name");
    CHECK(strcmp(sbw_field_name(12345), "?") == 0, "out-of-range name");
}

int main(int argc, char **argv) {
    if (argc != 2) {
        fprintf(stderr, "usage: %s VECTORS.txt\n", argv[0]);
        return 2;
    }
    /* The header's sizes are what the C compiler lays out. */
    CHECK(sizeof(SbwTorqueF32) == SBW_TORQUE_F32_SIZE, "sizeof SbwTorqueF32");
    CHECK(_Alignof(SbwSwitchableF64) == SBW_STORAGE_ALIGN, "alignof SbwSwitchableF64");
    long compared = compare_sequence(argv[1]);
    if (failures == 0) printf("bit-identical: %ld commands\n", compared);
    check_error_codes();
    if (failures == 0) printf("error codes: all %zu bad parameter sets and the storage cases\n",
                              sizeof BAD / sizeof BAD[0]);
    if (failures) fprintf(stderr, "%d failures\n", failures);
    return failures ? 1 : 0;
}
