/* The web's side of the shared FMU glue: the fmu_model_* hooks of instance.h, Model Exchange
 * and the directional derivatives, on the physics of model.c and the solver of solver.c. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "instance.h"
#include "web_instance.h"

/* ---- life cycle --------------------------------------------------------------------------- */

static bool held(const Instance *inst) { return inst->data.time < inst->data.p.releaseTime; }

/* Until exitInitializationMode succeeds (in every state the instance can be in then, also the
 * error state an initialization ends in) the state follows the release parameters. */
static void sync_release_state(Instance *inst) {
    if (!inst->data.initialized) model_release_state(&inst->data.p, inst->data.s);
}

void fmu_model_reset(InstanceData *d) {
    d->d = model_derive(&d->p);
    model_release_state(&d->p, d->s);
}

void fmu_model_parameters_changed(InstanceData *d) { d->d = model_derive(&d->p); }

const char *fmu_model_check_inputs(const InstanceData *d) { return model_check_inputs(&d->p, &d->u); }

/* Which tolerance the solver uses in Co-Simulation: the importer's, when it defines one
 * (setupExperiment / enterInitializationMode with toleranceDefined), whatever solver.tolerance is
 * set to before or after it; solver.tolerance only when the importer defines none. Chosen at
 * exitInitializationMode, and logged there. In Model Exchange the importer integrates: its
 * tolerance is its own solver's, and the FMU neither uses nor judges it. */
Status fmu_model_set_tolerance(Instance *inst, double tolerance) {
    if (inst->data.kind != KIND_COSIMULATION) return STATUS_OK;
    if (isfinite(tolerance) && tolerance >= 1e-14 && tolerance <= 1e-2) {
        inst->data.importerTolerance = tolerance;
        inst->data.importerToleranceDefined = true;
        return STATUS_OK;
    }
    instance_log(inst, STATUS_WARNING, "logStatusWarning",
                 "the importer's tolerance %g is outside [1e-14, 1e-2], so it is ignored: "
                 "solver.tolerance is used",
                 tolerance);
    return STATUS_WARNING;
}

static void choose_tolerance(Instance *inst) {
    InstanceData *d = &inst->data;
    d->relTol = d->importerToleranceDefined ? d->importerTolerance : d->p.tolerance;
    if (d->kind != KIND_COSIMULATION) return; /* no internal solver: nothing to say */
    instance_log(inst, STATUS_OK, "logEvents", "relative tolerance %g (%s)", d->relTol,
                 d->importerToleranceDefined ? "the importer's; solver.tolerance is not used"
                                             : "solver.tolerance; the importer defined none");
}

/* taut.* are discrete (FMI Booleans cannot be continuous): in continuous-time mode they keep
 * the values of the last event, elsewhere (initialisation, event mode, the communication points
 * of Co-Simulation) they follow the state and are latched. A line's switch is an event (its
 * stretch is an event indicator), so they are never stale for longer than the importer's root
 * search. */
static void latch_taut(InstanceData *d) {
    bool *taut[N_LINES] = {&d->o.tautRadial1, &d->o.tautRadial2, &d->o.tautTension};
    for (int i = 0; i < N_LINES; i++) {
        if (d->mode == MODE_CONTINUOUS) *taut[i] = d->latchedTaut[i];
        else d->latchedTaut[i] = *taut[i];
    }
}

/* An error (logged) where the outputs would not be finite, e.g. with the spider on a line
 * anchor, where the line directions are undefined. */
Status fmu_model_update_outputs(Instance *inst) {
    InstanceData *d = &inst->data;
    sync_release_state(inst);
    model_outputs(&d->p, &d->d, &d->u, d->s, held(inst), &d->o);
    latch_taut(d);
    if (!instance_outputs_finite(inst)) {
        instance_log(inst, STATUS_ERROR, "logStatusError",
                     "the outputs are undefined at x = %g m, y = %g m: the spider sits on a line "
                     "anchor (move release.x0/release.y0 or the state inside the web)",
                     d->s[IX], d->s[IY]);
        return STATUS_ERROR;
    }
    return STATUS_OK;
}

/* Absolute tolerances: the relative tolerance times a nominal size of each state. */
static void set_tolerances(InstanceData *d) {
    const double position = fmax(hypot(d->p.x0, d->p.y0), 1e-3 * d->p.radialRestLength);
    const double rate = sqrt((d->d.Kr + d->d.Kt) / d->p.mass);
    const double velocity = position * (rate > 0.0 ? rate : 1.0);
    const double energy = fmax(d->o.energyElastic, 0.5 * d->p.mass * velocity * velocity);
    const double nominal[N_STATES] = {position, velocity, position, velocity, energy};
    for (int i = 0; i < N_STATES; i++) d->absTol[i] = d->relTol * nominal[i];
}

Status fmu_model_exit_initialization(Instance *inst) {
    InstanceData *d = &inst->data;
    const char *problem = model_check_consistency(&d->p, &d->u);
    if (problem) return instance_fail(inst, "invalid parameters: %s", problem);
    if (instance_refresh_outputs(inst) != STATUS_OK) return STATUS_ERROR;
    choose_tolerance(inst);
    set_tolerances(d);
    memset(&d->solver, 0, sizeof d->solver);
    d->ahead = 0;
    return STATUS_OK;
}

/* ---- co-simulation -------------------------------------------------------------------------- */

static void rhs(void *context, const double s[N_STATES], double ds[N_STATES]) {
    const InstanceData *d = context;
    model_derivatives(&d->p, &d->d, &d->u, s, ds);
}

static void events(void *context, const double s[N_STATES], double g[N_LINES]) {
    const InstanceData *d = context;
    model_stretches(&d->p, &d->u, s[IX], s[IY], g);
}

/* The sentence that says why a doStep could not be completed and what to do about it: the
 * solver integrated from `from` to t, where it stopped with the step size h. */
static void solver_failure(SolverStatus status, double from, double t, double h, double tEnd,
                           double tolerance, char *text, size_t size) {
    switch (status) {
    case SOLVER_NOT_FINITE:
        snprintf(text, size,
                 "at t = %.9g s the state became NaN or infinite. Check that the parameters "
                 "are in their physical range.",
                 t);
        break;
    case SOLVER_TOO_MANY_STEPS:
        snprintf(text, size,
                 "at t = %.9g s: it has taken the 2e6 internal steps one doStep may take, and "
                 "they covered only %.3g s of the %.3g s asked for (the last was %.3g s). Use "
                 "communication steps of at most %.3g s, or check the stiffness and mass "
                 "parameters.",
                 t, t - from, tEnd - from, h, 0.5 * (t - from));
        break;
    default:
        snprintf(text, size,
                 "at t = %.9g s: the internal step fell below %.3g s and the error test still "
                 "fails. %s",
                 t, 1e-14 * fmax(1.0, fabs(tEnd)),
                 tolerance < 1e-2 ? "Loosen solver.tolerance or check the parameters."
                                  : "solver.tolerance is already the loosest (1e-2): check "
                                    "the parameters (the motion is too stiff or too fast).");
    }
}

/* Integrates from the state d->s at *t, or from where the solver already is when it is ahead
 * with the same inputs, until tEnd lies inside the last step, and reads the state at tEnd from it
 * into d->s. The solver's own steps do not depend on the communication points. On a failure the
 * state and the solver's memory are as before and *failedStep is the step size it had come down
 * to. */
static SolverStatus advance_dense(InstanceData *d, double *t, double tEnd, SolverObserver observe,
                                  void *observerContext, double *failedStep) {
    const bool sameInputs = memcmp(&d->aheadInputs, &d->u, sizeof d->u) == 0;
    if (!(d->ahead && sameInputs && tEnd <= d->aheadTime)) {
        const SolverProblem problem = {rhs, events, d, d->relTol,
                                       {d->absTol[0], d->absTol[1], d->absTol[2], d->absTol[3],
                                        d->absTol[4]},
                                       observe, observerContext, true, d->ahead && sameInputs};
        const SolverMemory before = d->solver;
        double front[N_STATES];
        SolverStatus status;
        if (d->ahead && sameInputs) {
            *t = d->aheadTime;
            memcpy(front, d->solver.last.s1, sizeof front);
        } else {
            memcpy(front, d->s, sizeof front);
        }
        status = solver_advance(&problem, &d->solver, t, front, tEnd);
        if (status != SOLVER_OK) {
            *failedStep = d->solver.hNext;
            d->solver = before;
            return status;
        }
        d->ahead = 1;
        d->aheadTime = *t;
        d->aheadInputs = d->u;
    }
    /* in place: a copy through a local array would be read back across the stores that wrote
     * it, which no store forwarding covers */
    if (tEnd >= d->aheadTime) memcpy(d->s, d->solver.last.s1, sizeof d->solver.last.s1);
    else dense_state(&d->solver.last, tEnd, d->s);
    *t = tEnd;
    return SOLVER_OK;
}

/* Says once per instance that inputs set while the spider is held have no effect until the
 * release. */
static void note_held_inputs(Instance *inst, double currentTime) {
    InstanceData *d = &inst->data;
    if (d->heldInputsLogged || !(currentTime < d->p.releaseTime)) return;
    if (d->u.forceX == 0.0 && d->u.forceY == 0.0 && d->u.tensionRestLengthChange == 0.0) return;
    d->heldInputsLogged = true;
    instance_log(inst, STATUS_WARNING, "logStatusWarning",
                 "the inputs are ignored until release.time = %g s: the spider holds the web "
                 "still before it, and they act from then on",
                 d->p.releaseTime);
}

Status fmu_model_do_step(Instance *inst, double currentTime, double tEnd) {
    note_held_inputs(inst, currentTime);
    return web_do_step_observed(inst, currentTime, tEnd, NULL, NULL);
}

Status web_do_step_observed(Instance *inst, double currentTime, double tEnd,
                            SolverObserver observe, void *observerContext) {
    InstanceData *d = &inst->data;
    double t = currentTime;
    if (t < d->p.releaseTime) t = fmin(tEnd, d->p.releaseTime); /* the spider holds still */
    if (t < tEnd) {
        const double from = t;
        double failedStep = 0.0;
        const SolverStatus status =
            advance_dense(d, &t, tEnd, observe, observerContext, &failedStep);
        if (status != SOLVER_OK) {
            /* the instance stays at the communication point, where it is consistent: the master
             * may retry with a shorter step (lastSuccessfulTime is the communication point) */
            char detail[512];
            solver_failure(status, from, t, failedStep, tEnd, d->relTol, detail, sizeof detail);
            instance_log(inst, STATUS_DISCARD, "logStatusDiscard",
                         "doStep from t = %.9g s discarded: the FMU stays at that time. The "
                         "solver failed %s",
                         currentTime, detail);
            return STATUS_DISCARD;
        }
    }
    return STATUS_OK;
}

/* ---- model exchange ------------------------------------------------------------------------- */

static Status check_size(Instance *inst, const char *what, size_t n, size_t expected) {
    if (n == expected) return STATUS_OK;
    instance_log(inst, STATUS_ERROR, "logStatusError",
                 "%s: this FMU has %u of them, not %u", what, (unsigned)expected, (unsigned)n);
    return STATUS_ERROR;
}

Status instance_set_time(Instance *inst, double time) {
    if (!isfinite(time)) {
        instance_log(inst, STATUS_ERROR, "logStatusError", "setTime: time must be finite");
        return STATUS_ERROR;
    }
    inst->data.time = time;
    inst->data.outputsValid = false;
    return STATUS_OK;
}

Status instance_set_states(Instance *inst, const double *states, size_t n) {
    if (check_size(inst, "setContinuousStates: number of states", n, N_STATES)) return STATUS_ERROR;
    for (size_t i = 0; i < n; i++)
        if (!isfinite(states[i])) {
            instance_log(inst, STATUS_ERROR, "logStatusError",
                         "setContinuousStates: state %u is not finite", (unsigned)i);
            return STATUS_ERROR;
        }
    memcpy(inst->data.s, states, sizeof inst->data.s);
    inst->data.outputsValid = false;
    return STATUS_OK;
}

Status instance_get_states(Instance *inst, double *states, size_t n) {
    if (check_size(inst, "getContinuousStates: number of states", n, N_STATES)) return STATUS_ERROR;
    sync_release_state(inst);
    memcpy(states, inst->data.s, sizeof inst->data.s);
    return STATUS_OK;
}

Status instance_get_derivatives(Instance *inst, double *derivatives, size_t n) {
    if (check_size(inst, "getDerivatives: number of states", n, N_STATES)) return STATUS_ERROR;
    if (instance_refresh_outputs(inst) != STATUS_OK) return STATUS_ERROR;
    if (held(inst)) {
        for (size_t i = 0; i < n; i++) derivatives[i] = 0.0;
        return STATUS_OK;
    }
    model_derivatives(&inst->data.p, &inst->data.d, &inst->data.u, inst->data.s, derivatives);
    return STATUS_OK;
}

Status instance_get_event_indicators(Instance *inst, double *indicators, size_t n) {
    if (check_size(inst, "getEventIndicators: number of indicators", n, N_LINES))
        return STATUS_ERROR;
    sync_release_state(inst);
    model_stretches(&inst->data.p, &inst->data.u, inst->data.s[IX], inst->data.s[IY], indicators);
    return STATUS_OK;
}

/* The nominal size of each state, as modelDescription.xml declares it (buildtools/
 * model_description.py, STATE_NOMINALS; a test checks they agree): for importers that scale
 * their error control. The solver's own absolute tolerances follow the parameters. */
static const double STATE_NOMINALS[N_STATES] = {1e-2, 1.0, 1e-2, 1.0, 1e-5};

Status instance_get_nominals(Instance *inst, double *nominals, size_t n) {
    if (check_size(inst, "getNominalsOfContinuousStates: number of states", n, N_STATES))
        return STATUS_ERROR;
    for (size_t i = 0; i < n; i++) nominals[i] = STATE_NOMINALS[i];
    return STATUS_OK;
}

bool instance_next_time_event(const Instance *inst, double *time) {
    if (!held(inst)) return false;
    *time = inst->data.p.releaseTime;
    return true;
}

/* ---- directional derivatives ---------------------------------------------------------------- */

/* The variables of the state vector, of its derivatives and of the inputs, in the order of
 * model.h's state vector and of model_input_jacobian's columns (fx, fy, dL). */
enum { N_INPUTS = 3 };
static const unsigned STATE_VR[N_STATES] = {MODEL_STATE_OUTPUTS};
static const unsigned DERIVATIVE_VR[N_STATES] = {VR_DER_POSITION_X, VR_DER_VELOCITY_X,
                                                 VR_DER_POSITION_Y, VR_DER_VELOCITY_Y,
                                                 VR_DER_ENERGY_DISSIPATED};
static const unsigned INPUT_VR[N_INPUTS] = {VR_INPUT_FORCE_X, VR_INPUT_FORCE_Y,
                                            VR_INPUT_TENSION_REST_LENGTH_CHANGE};

/* The position of vr in list[0..n), or -1. */
static int index_in(const unsigned *list, int n, unsigned vr) {
    for (int i = 0; i < n; i++)
        if (list[i] == vr) return i;
    return -1;
}

static int state_index(unsigned vr) { return index_in(STATE_VR, N_STATES, vr); }

/* The row of the state derivatives an unknown is, where it is one (the accelerations and the
 * dissipated power repeat derivatives), else -1. */
static int derivative_row(unsigned vr) {
    switch (vr) {
    case VR_ACCELERATION_X: return IVX;
    case VR_ACCELERATION_Y: return IVY;
    case VR_POWER_DISSIPATION: return IEDISS;
    default: return index_in(DERIVATIVE_VR, N_STATES, vr);
    }
}

/* Where a Real variable may stand in a directional derivative. */
typedef enum { ROLE_NONE, ROLE_PARAMETER, ROLE_INPUT, ROLE_STATE, ROLE_UNKNOWN } Role;

static Role role_of(unsigned vr) {
    if (state_index(vr) >= 0) return ROLE_STATE;
    switch (vr) {
#define ROLE_PARAMETER_ ROLE_PARAMETER
#define ROLE_INPUT_ ROLE_INPUT
#define ROLE_CALCULATED_ ROLE_UNKNOWN
#define ROLE_OUTPUT_ ROLE_UNKNOWN
#define ROLE_LOCAL_ ROLE_UNKNOWN
#define ROLE_INDEPENDENT_ ROLE_NONE
#define ROLE_CASE(vr, type, name, caus, var, init, unit, start, lo, hi, member, desc)           \
    case vr: return ROLE_##caus##_;
#define REAL_ONLY_REAL(...) __VA_ARGS__
#define REAL_ONLY_INTEGER(...)
#define REAL_ONLY_BOOLEAN(...)
#define VAR(vr, type, ...) REAL_ONLY_##type(ROLE_CASE(vr, type, __VA_ARGS__))
#include "variables.h"
#undef VAR
#undef ROLE_CASE
    default: return ROLE_NONE;
    }
}

/* The analytic partial of a state derivative, an acceleration, the dissipated power or a state
 * with respect to a state or an input (model_jacobian / model_input_jacobian); false for the
 * other unknowns. */
static bool analytic_partial(const Instance *inst, double J[N_STATES][N_STATES],
                             double B[N_STATES][N_INPUTS], unsigned unknown, unsigned known,
                             double *partial) {
    const int stateCol = state_index(known), inputCol = index_in(INPUT_VR, N_INPUTS, known);
    const int row = derivative_row(unknown);
    if (state_index(unknown) >= 0) {
        *partial = stateCol >= 0 && stateCol == state_index(unknown) ? 1.0 : 0.0;
        return true;
    }
    if (row < 0 || (stateCol < 0 && inputCol < 0)) return false;
    *partial = held(inst) ? 0.0 : (stateCol >= 0 ? J[row][stateCol] : B[row][inputCol]);
    return true;
}

/* A copy of the instance, silent, with `known` moved by `delta`; its value of `unknown`. */
static Status moved_value(const Instance *inst, unsigned known, double base, double delta,
                          unsigned unknown, double *value) {
    Instance trial = *inst;
    Status st = STATUS_OK;
    trial.emit = NULL; /* a refused trial value is not the importer's error */
    if (role_of(known) == ROLE_STATE) {
        trial.data.s[state_index(known)] = base + delta;
        trial.data.outputsValid = false;
    } else {
        st = instance_trial_set_real(&trial, known, base + delta);
    }
    return st == STATUS_OK ? instance_get_reals(&trial, &unknown, 1, value) : st;
}

/* d unknown / d known by central differences of the model's outputs on copies of the instance
 * (one-sided where the known sits at the end of its range), with a step of 1e-6 of the known's
 * size. */
static Status partial_by_difference(Instance *inst, unsigned unknown, unsigned known,
                                    double *partial) {
    double base, scale, h, up, down;
    const bool state = role_of(known) == ROLE_STATE;
    if (state) {
        const int k = state_index(known);
        base = inst->data.s[k];
        scale = inst->data.absTol[k] > 0.0 ? inst->data.absTol[k] / inst->data.relTol : 1e-3;
    } else {
        if (instance_get_reals(inst, &known, 1, &base) != STATUS_OK) return STATUS_ERROR;
        scale = 1e-3;
    }
    h = 1e-6 * fmax(fabs(base), scale);
    if (moved_value(inst, known, base, h, unknown, &up) == STATUS_OK) {
        if (moved_value(inst, known, base, -h, unknown, &down) == STATUS_OK) {
            *partial = (up - down) / (2.0 * h);
            return STATUS_OK;
        }
        if (instance_get_reals(inst, &unknown, 1, &down) != STATUS_OK) return STATUS_ERROR;
        *partial = (up - down) / h;
        return STATUS_OK;
    }
    if (moved_value(inst, known, base, -h, unknown, &down) != STATUS_OK ||
        instance_get_reals(inst, &unknown, 1, &up) != STATUS_OK) {
        instance_log(inst, STATUS_ERROR, "logStatusError",
                     "getDirectionalDerivative: the outputs are undefined next to the current "
                     "value of known %u",
                     known);
        return STATUS_ERROR;
    }
    *partial = (up - down) / h;
    return STATUS_OK;
}

static Status check_known(Instance *inst, unsigned known) {
    const Role role = role_of(known);
    const bool initializing = !inst->data.initialized;
    if (role == ROLE_INPUT || (role == ROLE_STATE && !initializing) ||
        (role == ROLE_PARAMETER && initializing))
        return STATUS_OK;
    instance_log(inst, STATUS_ERROR, "logStatusError",
                 "getDirectionalDerivative: known %u is not %s", known,
                 initializing ? "an input or a Real parameter (in Initialization Mode the states "
                                "follow from release.x0 and release.y0)"
                              : "a state or an input (parameters are fixed after initialization)");
    return STATUS_ERROR;
}

Status instance_directional_derivative(Instance *inst, const unsigned *unknowns, size_t nUnknown,
                                       const unsigned *knowns, size_t nKnown,
                                       const double *seed, double *sensitivity) {
    InstanceData *d = &inst->data;
    double J[N_STATES][N_STATES], B[N_STATES][N_INPUTS];
    if (instance_refresh_outputs(inst) != STATUS_OK) return STATUS_ERROR;
    model_jacobian(&d->p, &d->d, &d->u, d->s, J);
    model_input_jacobian(&d->p, &d->d, &d->u, d->s, B);
    for (size_t j = 0; j < nKnown; j++)
        if (check_known(inst, knowns[j]) != STATUS_OK) return STATUS_ERROR;
    for (size_t i = 0; i < nUnknown; i++)
        if (role_of(unknowns[i]) != ROLE_UNKNOWN && role_of(unknowns[i]) != ROLE_STATE) {
            instance_log(inst, STATUS_ERROR, "logStatusError",
                         "getDirectionalDerivative: unknown %u is not an output, a state "
                         "derivative or a calculated parameter",
                         unknowns[i]);
            return STATUS_ERROR;
        }
    for (size_t i = 0; i < nUnknown; i++) {
        double sum = 0.0;
        for (size_t j = 0; j < nKnown; j++) {
            double partial;
            if (seed[j] == 0.0) continue;
            if (role_of(knowns[j]) == ROLE_PARAMETER ||
                !analytic_partial(inst, J, B, unknowns[i], knowns[j], &partial))
                if (partial_by_difference(inst, unknowns[i], knowns[j], &partial) != STATUS_OK)
                    return STATUS_ERROR;
            sum += partial * seed[j];
        }
        sensitivity[i] = sum;
    }
    return STATUS_OK;
}

/* ---- FMU state --------------------------------------------------------------------------- */

void fmu_model_state_fields(InstanceData *d, StateCodec *codec) {
    if (codec->reading) d->solver.haveEndDerivative = false; /* recomputed when needed */
    for (int i = 0; i < N_STATES; i++) codec_double(codec, &d->s[i]);
    for (int i = 0; i < N_STATES; i++) codec_double(codec, &d->absTol[i]);
    for (int i = 0; i < N_LINES; i++) codec_bool(codec, &d->latchedTaut[i]);
    codec_double(codec, &d->relTol);
    codec_double(codec, &d->importerTolerance);
    codec_bool(codec, &d->importerToleranceDefined);
    codec_double(codec, &d->solver.hNext);
    codec_long(codec, &d->solver.steps);
    codec_long(codec, &d->solver.rejectedSteps);
    codec_long(codec, &d->solver.rhsCalls);
    codec_long(codec, &d->solver.switches);
    codec_double(codec, &d->solver.last.t);
    codec_double(codec, &d->solver.last.h);
    if (codec->reading) dense_set_inverse(&d->solver.last); /* not saved: follows from h */
    for (int i = 0; i < N_STATES; i++) {
        codec_double(codec, &d->solver.last.s0[i]);
        codec_double(codec, &d->solver.last.s1[i]);
        for (int j = 0; j < 3; j++) codec_double(codec, &d->solver.last.c[j][i]);
    }
    for (int i = 0; i < N_LINES; i++) codec_int(codec, &d->solver.sides[i]);
    codec_int(codec, &d->ahead);
    codec_double(codec, &d->aheadTime);
    codec_double(codec, &d->aheadInputs.forceX);
    codec_double(codec, &d->aheadInputs.forceY);
    codec_double(codec, &d->aheadInputs.tensionRestLengthChange);
}

/* The solver's last step is finite and, while the solver is ahead, spans the time. */
static bool ahead_valid(const InstanceData *d) {
    const DenseStep *last = &d->solver.last;
    const double inputs[3] = {d->aheadInputs.forceX, d->aheadInputs.forceY,
                              d->aheadInputs.tensionRestLengthChange};
    if (!isfinite(last->t) || !isfinite(last->h) || !isfinite(d->aheadTime)) return false;
    for (int i = 0; i < N_STATES; i++)
        if (!isfinite(last->s0[i]) || !isfinite(last->s1[i]) || !isfinite(last->c[0][i]) ||
            !isfinite(last->c[1][i]) || !isfinite(last->c[2][i]))
            return false;
    for (int i = 0; i < 3; i++)
        if (!isfinite(inputs[i])) return false;
    for (int i = 0; i < N_LINES; i++)
        if (d->solver.sides[i] < -1 || d->solver.sides[i] > 1) return false;
    if (d->ahead == 0) return true;
    return d->ahead == 1 && last->h > 0.0 && last->t <= d->time && d->time <= d->aheadTime;
}

const char *fmu_model_invalid_state(const InstanceData *d) {
    for (int i = 0; i < N_STATES; i++)
        if (!isfinite(d->s[i]) || !isfinite(d->absTol[i])) return "a state is not finite";
    if (!isfinite(d->solver.hNext) || d->solver.hNext < 0.0)
        return "the time or the solver's step is not valid";
    if (!ahead_valid(d)) return "the solver's last step does not hold the communication point";
    if (d->initialized) {
        for (int i = 0; i < N_STATES; i++)
            if (!(d->absTol[i] > 0.0)) return "a solver tolerance is not positive";
        if (!(d->relTol >= 1e-14 && d->relTol <= 1e-2)) return "the relative tolerance is not valid";
    }
    if (d->importerToleranceDefined &&
        !(d->importerTolerance >= 1e-14 && d->importerTolerance <= 1e-2))
        return "the importer's tolerance is not valid";
    return NULL;
}
