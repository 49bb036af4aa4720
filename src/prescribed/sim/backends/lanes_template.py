"""The fixed C text of the lane loop (see :mod:`.lanes_source`).

It is the driver of :func:`prescribed.sim.kernel.run_one` without recorded rows
(the ideal actuator or rotors, sensor delay and noise, as :mod:`.lanes` says): the
order of the steps, the checks that end a run, parking a stopped lane, the sensors'
ring buffer and their random stream (SplitMix64 and Box-Muller as
:mod:`prescribed.model.sensors` draws them). What the steps compute (law, reference,
disturbance, plant, rotors, metrics) is translated from Python and named by the
``PR_*`` macros defined in the generated part above it.
"""

LOOP = r"""
#include <stdlib.h>
#define PR_PI 3.141592653589793
#ifdef _OPENMP
#include <omp.h>
#endif

typedef struct {
    const double *x0, *memory, *J, *J_inv, *B, *limit;
    const metrics_params *spec;
    const law_params *law;
    const reference_params *ref;
    const disturbance_params *dist;
    double *metrics, *final;
    long *status;
    const long *delay;
    const double *attitude_noise, *rate_noise;
    const unsigned long long *seeds;
    const actuator_params *actuator;
    double dt;
    long substeps, steps, history;
    /* set non-zero by the caller: every run still going ends PR_TIMEOUT at its next instant */
    const volatile long *stop;
    /* per run: the law's fault (1: wrote outside tau, 2: outside its memory) and its time */
    double *fault;
} pr_job;

/* Guard values on either side of each lane's tau and memory, checked after every call. */
#define PR_GUARD 8
#define PR_SENTINEL (-7.25e300)

#if PR_SENSORS
/* prescribed.model.sensors: SplitMix64, a uniform in (0, 1) and a Box-Muller draw. */
static inline __attribute__((always_inline)) double pr_uniform(unsigned long long *state)
{
    unsigned long long z;
    *state += 0x9E3779B97F4A7C15ULL;
    z = *state;
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
    z = z ^ (z >> 31);
    return ((double)(z >> 11) + 0.5) * (1.0 / 9007199254740992.0);
}

static inline __attribute__((always_inline)) double pr_gaussian(unsigned long long *state)
{
    double u1 = pr_uniform(state);
    double u2 = pr_uniform(state);
    return sqrt(-2.0 * log(u1)) * cos(2.0 * PR_PI * u2);
}
#endif

/* The checks that end a run, for every lane (vectorised): the status each lane would stop
 * with at this instant, in the kernel's order (non-finite state, the law's singularity on
 * the quaternion plant, non-finite torque), or PR_OK. */
static __attribute__((noinline)) void pr_check_lanes(const double (*restrict y)[PR_W],
                                                    const double (*restrict obs)[PR_W],
                                                    const double (*restrict tq)[PR_W],
                                                    const double *restrict limit,
                                                    long *restrict stop)
{
    int l;
#pragma GCC unroll 1
#pragma GCC ivdep
    for (l = 0; l < PR_W; ++l) {
        int finite = 1, torque, singular, j;
        for (j = 0; j < PR_NS; ++j) {
            finite &= isfinite(y[j][l]) != 0;
        }
        singular = PR_QUATERNION && PR_SINGULAR && fabs(obs[1][l]) > limit[l];
        torque = isfinite(tq[0][l]) && isfinite(tq[1][l]) && isfinite(tq[2][l]);
        stop[l] = !finite ? PR_DIVERGED : singular ? PR_LAW_SINGULAR : !torque ? PR_DIVERGED
                                                                               : PR_OK;
    }
}

/* metrics_update of prescribed.sim.metrics (translated) for every live lane. */
static __attribute__((noinline)) void pr_metrics_lanes(
    double (*restrict acc)[PR_W], const long *restrict alive, long k, double t,
    const double (*restrict err)[PR_W], const double (*restrict tq)[PR_W],
    const long *restrict saturated, double dt, long last, const double (*restrict mT)[PR_W])
{
    int l;
#pragma GCC unroll 1
#pragma GCC ivdep
    for (l = 0; l < PR_W; ++l) {
        double a[PR_ACC], tau[3];
        metrics_params q;
        int j;
        if (!alive[l]) {
            continue;
        }
        metrics_unpack(mT, l, &q);
#pragma GCC unroll 128
        for (j = 0; j < PR_ACC; ++j) {
            a[j] = acc[j][l];
        }
        tau[0] = tq[0][l];
        tau[1] = tq[1][l];
        tau[2] = tq[2][l];
        PR_METRICS_UPDATE(a, k, t, err[0][l], err[1][l], err[2][l], tau, (int)saturated[l], dt,
                          last, &q);
#pragma GCC unroll 128
        for (j = 0; j < PR_ACC; ++j) {
            acc[j][l] = a[j];
        }
    }
}

/* Keep a stopped lane's last state, then park it on a benign state that it computes on. */
static void pr_park(double y[PR_NS][PR_W], double tq[3][PR_W], double mem[PR_MS][PR_W],
                    double cmd[4][PR_W], double s0[4][PR_W], double speed[4][PR_W], int l,
                    double *final)
{
    int j;
    for (j = 0; j < PR_MS; ++j) {
        mem[j][l] = 0.0;
    }
    for (j = 0; j < 4; ++j) { /* no torque from the motors of a parked lane */
        cmd[j][l] = s0[j][l] = speed[j][l] = 0.0;
    }
    for (j = 0; j < PR_NS; ++j) {
        final[j] = y[j][l];
    }
    for (j = 0; j < PR_NS; ++j) {
        y[j][l] = 0.0;
    }
    if (PR_QUATERNION) {
        y[0][l] = 1.0;
    }
    for (j = 0; j < 3; ++j) {
        tq[j][l] = 0.0;
    }
}

/* The true (Θ, ω) of every lane of a block: observe of prescribed.sim.kernel (translated). */
static __attribute__((noinline)) void pr_observe_lanes(const double (*restrict y)[PR_W],
                                                      double (*restrict xt)[PR_W])
{
    int l;
#pragma GCC unroll 1
#pragma GCC ivdep
    for (l = 0; l < PR_W; ++l) {
        double ys[PR_NS], out[6];
        int j;
        for (j = 0; j < PR_NS; ++j) {
            ys[j] = y[j][l];
        }
        PR_OBSERVE(ys, out);
        for (j = 0; j < 6; ++j) {
            xt[j][l] = out[j];
        }
    }
}

#if PR_SENSORS
/* Gaussian noise added to every lane's measurement, in prescribed.model.sensors.measure's
 * order (three attitude draws if its σ > 0, then three rate draws if its σ > 0); the
 * draws are made in every lane and kept where the σ is positive (vectorised). */
static __attribute__((noinline)) void pr_noise_lanes(double (*restrict xm)[PR_W],
                                                    unsigned long long *restrict rng,
                                                    const double *restrict sa,
                                                    const double *restrict sr)
{
    int l;
#pragma GCC unroll 1
#pragma GCC ivdep
    for (l = 0; l < PR_W; ++l) {
        unsigned long long before = rng[l], state = before;
        double g[6];
        int j;
        for (j = 0; j < 3; ++j) {
            g[j] = pr_gaussian(&state);
        }
        state = sa[l] > 0.0 ? state : before;
        before = state;
        for (j = 3; j < 6; ++j) {
            g[j] = pr_gaussian(&state);
        }
        rng[l] = sr[l] > 0.0 ? state : before;
        for (j = 0; j < 3; ++j) {
            xm[j][l] = sa[l] > 0.0 ? xm[j][l] + sa[l] * g[j] : xm[j][l];
        }
        for (j = 3; j < 6; ++j) {
            xm[j][l] = sr[l] > 0.0 ? xm[j][l] + sr[l] * g[j] : xm[j][l];
        }
    }
}
#endif

#if !PR_DEFERRED
#define PR_TORQUE_NO_DEFER(t, x, r, q, m, u, deferred) PR_TORQUE(t, x, r, q, m, u)
#endif

/* Reference and law for lane l of a block, from the measured state. `vector` (a constant
 * where it is inlined) picks the law's copy: the vector pass's, which raises *deferred
 * where the full code must run the step (PR_DEFERRED), or the full scalar code. tau and
 * the memory lie between guard values; *fault is 1 when the law wrote outside tau, 2
 * outside its memory, else 0. */
static inline __attribute__((always_inline)) void pr_law_lane(
    int l, int vector, double t, const double (*restrict xm)[PR_W], double (*restrict rf)[PR_W],
    double (*restrict tq)[PR_W], const double (*restrict lT)[PR_W],
    const double (*restrict rT)[PR_W], double (*restrict mem)[PR_W], double *deferred,
    double *fault)
{
    double x[6], r[9], ug[3 + 2 * PR_GUARD], mg[PR_MS + 2 * PR_GUARD];
    double *const u = ug + PR_GUARD, *const m = mg + PR_GUARD;
    long outside_tau = 0, outside_memory = 0;
    law_params q;
    reference_params rq;
    int j;
    (void)deferred;
    law_unpack(lT, l, &q);
    reference_unpack(rT, l, &rq);
    /* copies unrolled whole: a loop left inside the lane loop (GCC unrolls up to 16
     * iterations by itself) makes a loop nest, which GCC 12 does not vectorise */
#pragma GCC unroll 128
    for (j = 0; j < PR_MS; ++j) {
        m[j] = mem[j][l];
    }
#pragma GCC unroll 128
    for (j = 0; j < PR_GUARD; ++j) {
        ug[j] = ug[PR_GUARD + 3 + j] = mg[j] = mg[PR_GUARD + PR_MEMORY + j] = PR_SENTINEL;
    }
#pragma GCC unroll 128
    for (j = 0; j < 6; ++j) {
        x[j] = xm[j][l];
    }
    PR_REFERENCE(t, &rq, r);
    if (vector) {
        PR_TORQUE_VECTOR(t, x, r, &q, m, u, deferred);
    } else {
        PR_TORQUE(t, x, r, &q, m, u);
    }
#pragma GCC unroll 128
    for (j = 0; j < PR_GUARD; ++j) {
        outside_tau |= (ug[j] != PR_SENTINEL) | (ug[PR_GUARD + 3 + j] != PR_SENTINEL);
        outside_memory |= (mg[j] != PR_SENTINEL) | (mg[PR_GUARD + PR_MEMORY + j] != PR_SENTINEL);
    }
    *fault = outside_tau ? 1.0 : outside_memory ? 2.0 : 0.0;
#pragma GCC unroll 128
    for (j = 0; j < PR_MS; ++j) {
        mem[j][l] = m[j];
    }
    rf[0][l] = r[0];
    rf[1][l] = r[1];
    rf[2][l] = r[2];
    tq[0][l] = u[0];
    tq[1][l] = u[1];
    tq[2][l] = u[2];
}

/* The vector pass of the law over the lanes of a block (vectorised).
 *
 * What lets GCC vectorise it: a function of its own whose pointers are restrict,
 * every array struct-of-arrays and read at unit stride, each lane's parameter
 * structs rebuilt on the stack from those columns, no `omp simd` (its lane-private
 * copies of address-taken arrays stop GCC 12), and no unrolling of the lane loop
 * before the vectoriser sees it. The law's branches are if-converted: both sides
 * are computed and the kernel's side is selected, so each lane's result is the
 * scalar code's. Partial redundancy elimination is off here: it turns a test of a value
 * chosen by a condition into a choice between boolean values, which GCC 12 does not
 * vectorise (no result changes). */
#if defined(__GNUC__) && !defined(__clang__)
#define PR_VECTOR_PASS __attribute__((noinline, optimize("no-tree-pre")))
#else
#define PR_VECTOR_PASS __attribute__((noinline))
#endif
static PR_VECTOR_PASS void pr_law_lanes_vector(
    double t, const double (*restrict xm)[PR_W], double (*restrict rf)[PR_W],
    double (*restrict tq)[PR_W], const double (*restrict lT)[PR_W],
    const double (*restrict rT)[PR_W], double (*restrict mem)[PR_W],
    double *restrict deferred, double *restrict fault)
{
    int l;
#pragma GCC unroll 1
#pragma GCC ivdep
    for (l = 0; l < PR_W; ++l) {
        double flag = 0.0, outside = 0.0;
        pr_law_lane(l, 1, t, xm, rf, tq, lT, rT, mem, &flag, &outside);
        deferred[l] = flag;
        fault[l] = outside;
    }
}

#if PR_DEFERRED
/* The full scalar code of the law for lane l alone (not inlined: its loop stays scalar). */
static __attribute__((noinline)) void pr_law_lane_scalar(
    int l, double t, const double (*restrict xm)[PR_W], double (*restrict rf)[PR_W],
    double (*restrict tq)[PR_W], const double (*restrict lT)[PR_W],
    const double (*restrict rT)[PR_W], double (*restrict mem)[PR_W], double *fault)
{
    pr_law_lane(l, 0, t, xm, rf, tq, lT, rT, mem, NULL, fault);
}
#endif

/* Reference and law for every lane of a block: the vector pass, then, with PR_DEFERRED,
 * the full scalar code of the step for each lane the vector pass flagged, from that
 * lane's memory as it was before the step. */
static void pr_law_lanes(
    double t, const double (*restrict xm)[PR_W], double (*restrict rf)[PR_W],
    double (*restrict tq)[PR_W], const double (*restrict lT)[PR_W],
    const double (*restrict rT)[PR_W], double (*restrict mem)[PR_W], double *restrict fault)
{
    double deferred[PR_W];
#if PR_DEFERRED
    double saved[PR_MS][PR_W];
    int l, j;
    for (j = 0; j < PR_MS; ++j) {
        for (l = 0; l < PR_W; ++l) {
            saved[j][l] = mem[j][l];
        }
    }
#endif
    pr_law_lanes_vector(t, xm, rf, tq, lT, rT, mem, deferred, fault);
#if PR_DEFERRED
    for (l = 0; l < PR_W; ++l) {
        if (deferred[l] != 0.0) {
            for (j = 0; j < PR_MS; ++j) {
                mem[j][l] = saved[j][l];
            }
            pr_law_lane_scalar(l, t, xm, rf, tq, lT, rT, mem, fault + l);
        }
    }
#endif
}

/* One Runge-Kutta step of the plant for every lane of a block, torque held (vectorised,
 * as pr_law_lanes). */
static __attribute__((noinline)) void pr_rk_lanes(
    double t0, double h, double (*restrict y)[PR_W], const double (*restrict tq)[PR_W],
    const double (*restrict dT)[PR_W], const double (*restrict BT)[PR_W],
    const double (*restrict JT)[PR_W], const double (*restrict IT)[PR_W], double tk,
    const double (*restrict cmd)[PR_W], const double (*restrict s0)[PR_W],
    const double (*restrict aT)[PR_W])
{
    int l;
#pragma GCC unroll 1
#pragma GCC ivdep
    for (l = 0; l < PR_W; ++l) {
        double ys[PR_NS], out[9], d0, d1, d2, Jl[9], Il[9], Bl[9], u0, u1, u2;
        disturbance_params dq;
        int j;
        disturbance_unpack(dT, l, &dq);
        for (j = 0; j < 9; ++j) {
            Jl[j] = JT[j][l];
            Il[j] = IT[j][l];
            Bl[j] = BT[j][l];
        }
#if PR_ROTORS
        actuator_params aq;
        double cm[4], sp0[4];
        actuator_unpack(aT, l, &aq);
        for (j = 0; j < 4; ++j) {
            cm[j] = cmd[j][l];
            sp0[j] = s0[j][l];
        }
        (void)tq; /* the torque is the rotors' */
#else
        (void)tk;
        (void)cmd;
        (void)s0;
        (void)aT;
#endif
        PR_RK_STEP
    }
}

static void pr_block(const pr_job *job, long first, int used)
{
    double y[PR_NS][PR_W], xt[6][PR_W], rf[3][PR_W], tq[3][PR_W];
    double acc[PR_ACC][PR_W], mem[PR_MS][PR_W], err[3][PR_W];
    double limit[PR_W];
    /* the block's parameters as columns, one per scalar field */
    double lT[PR_LAW_F][PR_W], rT[PR_REFERENCE_F][PR_W], dT[PR_DISTURBANCE_F][PR_W];
    double JT[9][PR_W], IT[9][PR_W], BT[9][PR_W];
    double xm[6][PR_W];
    double (*obs)[PR_W] = PR_SENSORS ? xm : xt; /* what the law sees */
    /* rotors: commanded speeds, speeds at the command, speeds now (rad/s); the actuator
     * record and the metric settings as columns */
    double cmd[4][PR_W], s0[4][PR_W], speed[4][PR_W], aT[PR_ACTUATOR_F][PR_W];
    double mT[PR_METRICS_F][PR_W];
    long idx[PR_W], status[PR_W], stop[PR_W], alive[PR_W], saturated[PR_W];
    double fault[PR_W];
    int l, j, live = used;
#if PR_SENSORS
    /* ring buffers of the true state, (delay + 1) rows per lane, and each run's stream */
    double *hist = malloc(sizeof(double) * (size_t)job->history * 6 * PR_W);
    unsigned long long rng[PR_W];
    double sa[PR_W], sr[PR_W];
    long dl[PR_W];
    if (hist == NULL) {
        for (l = 0; l < used; ++l) {
            job->status[first + l] = -1; /* the caller raises MemoryError */
        }
        return;
    }
#endif
    const double dt = job->dt;
    const long steps = job->steps, substeps = job->substeps;
    const double h = dt / (double)substeps;
    long k;
    for (l = 0; l < PR_W; ++l) {
        long i = first + (l < used ? l : 0); /* padding lanes read the first run's inputs */
        idx[l] = i;
        alive[l] = l < used;
        status[l] = PR_OK;
        law_pack(&job->law[i], lT, l);
        reference_pack(&job->ref[i], rT, l);
        disturbance_pack(&job->dist[i], dT, l);
        for (j = 0; j < 9; ++j) {
            JT[j][l] = job->J[9 * i + j];
            IT[j][l] = job->J_inv[9 * i + j];
            BT[j][l] = job->B[9 * i + j];
        }
        for (j = 0; j < PR_NS; ++j) {
            y[j][l] = job->x0[PR_NS * i + j];
        }
        actuator_pack(&job->actuator[i], aT, l);
        metrics_pack(&job->spec[i], mT, l);
        for (j = 0; j < 4; ++j) {
            cmd[j][l] = s0[j][l] = speed[j][l] = 0.0;
        }
#if PR_ROTORS
        { /* start at hover: the speeds that give m g and no torque */
            const double zero[3] = {0.0, 0.0, 0.0};
            double c4[4];
            PR_ALLOCATE(&job->actuator[i], zero, c4);
            for (j = 0; j < 4; ++j) {
                speed[j][l] = c4[j];
            }
        }
#endif
#if PR_SENSORS
        rng[l] = job->seeds[i];
        sa[l] = job->attitude_noise[i];
        sr[l] = job->rate_noise[i];
        dl[l] = job->delay[i];
#endif
        for (j = 0; j < PR_MS; ++j) {
            mem[j][l] = j < PR_MEMORY ? job->memory[PR_MEMORY * i + j] : 0.0;
        }
        {
            double a[PR_ACC];
            PR_METRICS_START(a);
            for (j = 0; j < PR_ACC; ++j) {
                acc[j][l] = a[j];
            }
        }
        limit[l] = job->limit[i];
        saturated[l] = 0;
    }
    for (l = used; l < PR_W; ++l) { /* padding lanes compute on a benign state, unread */
        double scratch[PR_NS];
        pr_park(y, tq, mem, cmd, s0, speed, l, scratch);
    }
    for (k = 0; k <= steps && live > 0; ++k) {
        const double t = k * dt;
        long m;
        if (*job->stop != 0) { /* told to stop: the runs still going end here */
            for (l = 0; l < PR_W; ++l) {
                if (alive[l]) {
                    status[l] = PR_TIMEOUT;
                    alive[l] = 0;
                    pr_park(y, tq, mem, cmd, s0, speed, l, job->final + PR_NS * idx[l]);
                }
            }
            break;
        }
        pr_observe_lanes((const double (*)[PR_W])y, xt);
#if PR_SENSORS
        for (l = 0; l < PR_W; ++l) { /* the state of t_{k-delay}, in measure's ring buffer */
            long d = dl[l], write = k % (d + 1), read = (k - (d < k ? d : k)) % (d + 1);
            for (j = 0; j < 6; ++j) {
                hist[(write * 6 + j) * PR_W + l] = xt[j][l];
            }
            for (j = 0; j < 6; ++j) {
                xm[j][l] = hist[(read * 6 + j) * PR_W + l];
            }
        }
        pr_noise_lanes(xm, rng, sa, sr);
#endif
        pr_law_lanes(t, (const double (*)[PR_W])obs, rf, tq, (const double (*)[PR_W])lT,
                     (const double (*)[PR_W])rT, mem, fault);
        for (l = 0; l < PR_W; ++l) { /* a law that wrote outside tau or its memory: law_error */
            if (alive[l] && fault[l] != 0.0) {
                status[l] = PR_LAW_ERROR;
                alive[l] = 0;
                --live;
                job->fault[2 * idx[l]] = fault[l];
                job->fault[2 * idx[l] + 1] = t;
                pr_park(y, tq, mem, cmd, s0, speed, l, job->final + PR_NS * idx[l]);
            }
        }
        for (l = 0; l < PR_W; ++l) { /* a parked lane's law has no say over its plant */
            for (j = 0; j < 3; ++j) {
                tq[j][l] = alive[l] ? tq[j][l] : 0.0;
            }
        }
#ifndef PR_LANES_FLOOR
        /* the checks that end a run (vectorised); the rare lanes that stop, parked (scalar) */
        pr_check_lanes((const double (*)[PR_W])y, (const double (*)[PR_W])obs,
                       (const double (*)[PR_W])tq, limit, stop);
        for (l = 0; l < PR_W; ++l) {
            if (alive[l] && stop[l] != PR_OK) {
                status[l] = stop[l];
                alive[l] = 0;
                --live;
                pr_park(y, tq, mem, cmd, s0, speed, l, job->final + PR_NS * idx[l]);
            }
        }
        for (l = 0; l < PR_W; ++l) { /* z1, wrapped into (-pi, pi] on the quaternion plant */
            for (j = 0; j < 3; ++j) {
                err[j][l] = PR_QUATERNION ? PR_WRAP(xt[j][l] - rf[j][l]) : xt[j][l] - rf[j][l];
            }
        }
#if PR_ROTORS
        for (l = 0; l < PR_W; ++l) { /* allocate; a lag-free motor jumps to its command */
            const actuator_params *act = &job->actuator[idx[l]];
            double c4[4], tau[3], before[4], now[4];
            if (!alive[l]) {
                continue;
            }
            tau[0] = tq[0][l];
            tau[1] = tq[1][l];
            tau[2] = tq[2][l];
            saturated[l] = PR_ALLOCATE(act, tau, c4);
            for (j = 0; j < 4; ++j) {
                cmd[j][l] = c4[j];
                s0[j][l] = before[j] = speed[j][l];
            }
            PR_SPEEDS_AT(act, c4, before, 0.0, now);
            for (j = 0; j < 4; ++j) {
                speed[j][l] = now[j];
            }
        }
#endif
        pr_metrics_lanes(acc, alive, k, t, (const double (*)[PR_W])err,
                         (const double (*)[PR_W])tq, saturated, dt, steps,
                         (const double (*)[PR_W])mT);
        for (l = 0; l < PR_W; ++l) { /* gimbal lock ends an Euler-plant run after its metrics */
            if (!PR_QUATERNION && alive[l] && fabs(y[1][l]) > limit[l]) {
                status[l] = PR_GIMBAL;
                alive[l] = 0;
                --live;
                pr_park(y, tq, mem, cmd, s0, speed, l, job->final + PR_NS * idx[l]);
            }
        }
#endif
        if (k == steps) {
            break;
        }
        for (m = 0; m < substeps; ++m) {
            pr_rk_lanes(t + m * h, h, y, (const double (*)[PR_W])tq,
                        (const double (*)[PR_W])dT, (const double (*)[PR_W])BT,
                        (const double (*)[PR_W])JT, (const double (*)[PR_W])IT, t,
                        (const double (*)[PR_W])cmd, (const double (*)[PR_W])s0,
                        (const double (*)[PR_W])aT);
        }
#if PR_ROTORS
        for (l = 0; l < PR_W; ++l) { /* the speeds one period after the command */
            double c4[4], before[4], now[4];
            for (j = 0; j < 4; ++j) {
                c4[j] = cmd[j][l];
                before[j] = s0[j][l];
            }
            PR_SPEEDS_AT(&job->actuator[idx[l]], c4, before, dt, now);
            for (j = 0; j < 4; ++j) {
                speed[j][l] = now[j];
            }
        }
#endif
    }
#if PR_SENSORS
    free(hist);
#endif
    for (l = 0; l < used; ++l) {
        long i = idx[l];
        double lane[PR_ACC];
        for (j = 0; j < PR_ACC; ++j) {
            lane[j] = acc[j][l];
        }
        PR_METRICS_FINISH(lane, status[l] == PR_OK, dt, steps, job->metrics + PR_N_METRICS * i);
        job->status[i] = status[l];
        if (status[l] == PR_OK) {
            for (j = 0; j < PR_NS; ++j) {
                job->final[PR_NS * i + j] = y[j][l];
            }
        }
    }
}

/* Runs n runs, blocks of PR_W in parallel over threads (OpenMP when built with it). */
void pr_lanes(const pr_job *job, long n, int threads)
{
    long blocks = (n + PR_W - 1) / PR_W, b;
    (void)threads;
#ifdef _OPENMP
#pragma omp parallel for schedule(dynamic, 1) num_threads(threads)
#endif
    for (b = 0; b < blocks; ++b) {
        long first = b * PR_W;
        long rest = n - first;
        pr_block(job, first, (int)(rest < PR_W ? rest : PR_W));
    }
}

/* The law alone, as the lanes compute it, over n calls, its memory zero at every call k
 * with k % every == 0 and carried from one call to the next otherwise (the check of the
 * translation against the law's numba entry): call k reads
 * t[k], x[6k..], ref[9k..] and the parameter record p[k] (through the columns, as the lane
 * loop reads it) and writes row k of out (PR_MS + 3 doubles): tau, then the memory. The
 * vector copy runs first and a step it flags is run again with the full code, from the
 * memory it started with, as pr_law_lanes does. */
long pr_law_steps(long n, const double *t, const double *x, const double *ref,
                  const law_params *p, long every, double *out)
{
    double lT[PR_LAW_F][PR_W], mg[PR_MS + 2 * PR_GUARD], saved[PR_MS], xs[6], rs[9];
    double ug[3 + 2 * PR_GUARD];
    double *const u = ug + PR_GUARD, *const m = mg + PR_GUARD;
    law_params q;
    long k, outside;
    int j;
    for (j = 0; j < PR_GUARD; ++j) {
        ug[j] = ug[PR_GUARD + 3 + j] = mg[j] = mg[PR_GUARD + PR_MEMORY + j] = PR_SENTINEL;
    }
    for (k = 0; k < n; ++k) {
        double flag = 0.0;
        if (k % every == 0) {
            for (j = 0; j < PR_MEMORY; ++j) {  /* (without memory, m[0] is the upper guard) */
                m[j] = 0.0;
            }
        }
        law_pack(&p[k], lT, 0);
        law_unpack((const double (*)[PR_W])lT, 0, &q);
        for (j = 0; j < 6; ++j) {
            xs[j] = x[6 * k + j];
        }
        for (j = 0; j < 9; ++j) {
            rs[j] = ref[9 * k + j];
        }
        for (j = 0; j < PR_MS; ++j) {
            saved[j] = m[j];
        }
        PR_TORQUE_VECTOR(t[k], xs, rs, &q, m, u, &flag);
        if (flag != 0.0) {
            for (j = 0; j < PR_MS; ++j) {
                m[j] = saved[j];
            }
            PR_TORQUE(t[k], xs, rs, &q, m, u);
        }
        outside = 0;
        for (j = 0; j < PR_GUARD; ++j) {
            outside |= (ug[j] != PR_SENTINEL) | (ug[PR_GUARD + 3 + j] != PR_SENTINEL)
                | (mg[j] != PR_SENTINEL) | (mg[PR_GUARD + PR_MEMORY + j] != PR_SENTINEL);
        }
        if (outside) {  /* the law wrote outside tau or its memory: the calls before count */
            return k;
        }
        for (j = 0; j < 3; ++j) {
            out[(PR_MS + 3) * k + j] = u[j];
        }
        for (j = 0; j < PR_MS; ++j) {
            out[(PR_MS + 3) * k + 3 + j] = m[j];
        }
    }
    return n;
}
"""
