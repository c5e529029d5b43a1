/* An FMU instance independent of the FMI version and of the model: variables, call sequence,
 * stepping, state.
 *
 * fmi2.c and fmi3.c translate their API onto these functions. The glue (fmi2.c, fmi3.c,
 * instance.c) is shared by every FMU of the project and knows nothing of a model. Each model
 * brings
 *   - its table variables.h (build_fmu.py generates value_references.h from it: VR_<NAME>);
 *   - model_instance.h: MODEL_DATA_FIELDS (its part of InstanceData), MODEL_STATE_MAGIC,
 *     MODEL_CONTINUOUS_STATES and MODEL_EVENT_INDICATORS, MODEL_HAS_MODEL_EXCHANGE and
 *     MODEL_HAS_DIRECTIONAL_DERIVATIVES (0: the glue refuses those calls), and with continuous
 *     states MODEL_STATE_OUTPUTS, the output variable of each state in state order;
 *   - the fmu_model_* hooks below, and the Model Exchange and directional-derivative functions
 *     where it has them (web: web_instance.c; controller: controller/pid_instance.c).
 * Each function returns a Status and logs through the instance's logger; none of them aborts or
 * leaves a NaN in the outputs.
 */
#ifndef SLINGSHOT_INSTANCE_H
#define SLINGSHOT_INSTANCE_H

/* with a function prefix (fmu_prefix.h): the glue's functions (instance.c) */
#include "fmu_prefix.h"
#define instance_new FMU_NAME(instance_new)
#define instance_free FMU_NAME(instance_free)
#define instance_log FMU_NAME(instance_log)
#define instance_refuse_call FMU_NAME(instance_refuse_call)
#define instance_set_debug_logging FMU_NAME(instance_set_debug_logging)
#define instance_null_argument FMU_NAME(instance_null_argument)
#define instance_kind_is FMU_NAME(instance_kind_is)
#define instance_fail FMU_NAME(instance_fail)
#define instance_outputs_finite FMU_NAME(instance_outputs_finite)
#define instance_refresh_outputs FMU_NAME(instance_refresh_outputs)
#define instance_reset FMU_NAME(instance_reset)
#define instance_setup_experiment FMU_NAME(instance_setup_experiment)
#define instance_enter_initialization FMU_NAME(instance_enter_initialization)
#define instance_exit_initialization FMU_NAME(instance_exit_initialization)
#define instance_terminate FMU_NAME(instance_terminate)
#define instance_enter_event_mode FMU_NAME(instance_enter_event_mode)
#define instance_enter_continuous_time_mode FMU_NAME(instance_enter_continuous_time_mode)
#define instance_get_reals FMU_NAME(instance_get_reals)
#define instance_set_real FMU_NAME(instance_set_real)
#define instance_trial_set_real FMU_NAME(instance_trial_set_real)
#define instance_get_integers FMU_NAME(instance_get_integers)
#define instance_set_integer FMU_NAME(instance_set_integer)
#define instance_get_booleans FMU_NAME(instance_get_booleans)
#define instance_set_boolean FMU_NAME(instance_set_boolean)
#define instance_do_step FMU_NAME(instance_do_step)
#define instance_get_state FMU_NAME(instance_get_state)
#define instance_set_state FMU_NAME(instance_set_state)
#define instance_free_state FMU_NAME(instance_free_state)
#define instance_serialized_size FMU_NAME(instance_serialized_size)
#define instance_serialize FMU_NAME(instance_serialize)
#define instance_deserialize FMU_NAME(instance_deserialize)
#define codec_double FMU_NAME(codec_double)
#define codec_int FMU_NAME(codec_int)
#define codec_long FMU_NAME(codec_long)
#define codec_bool FMU_NAME(codec_bool)
/* ... and those each model implements */
#define fmu_model_reset FMU_NAME(fmu_model_reset)
#define fmu_model_parameters_changed FMU_NAME(fmu_model_parameters_changed)
#define fmu_model_check_inputs FMU_NAME(fmu_model_check_inputs)
#define fmu_model_set_tolerance FMU_NAME(fmu_model_set_tolerance)
#define fmu_model_update_outputs FMU_NAME(fmu_model_update_outputs)
#define fmu_model_exit_initialization FMU_NAME(fmu_model_exit_initialization)
#define fmu_model_do_step FMU_NAME(fmu_model_do_step)
#define fmu_model_state_fields FMU_NAME(fmu_model_state_fields)
#define fmu_model_invalid_state FMU_NAME(fmu_model_invalid_state)
#define instance_set_time FMU_NAME(instance_set_time)
#define instance_set_states FMU_NAME(instance_set_states)
#define instance_get_states FMU_NAME(instance_get_states)
#define instance_get_derivatives FMU_NAME(instance_get_derivatives)
#define instance_get_event_indicators FMU_NAME(instance_get_event_indicators)
#define instance_get_nominals FMU_NAME(instance_get_nominals)
#define instance_next_time_event FMU_NAME(instance_next_time_event)
#define instance_directional_derivative FMU_NAME(instance_directional_derivative)

#include <math.h>
#include <stdbool.h>
#include <stddef.h>

#include "model_instance.h" /* the model's side: MODEL_DATA_FIELDS and its constants */

typedef enum { STATUS_OK = 0, STATUS_WARNING, STATUS_DISCARD, STATUS_ERROR, STATUS_FATAL } Status;

typedef enum { KIND_COSIMULATION, KIND_MODEL_EXCHANGE } InstanceKind;

/* Call-sequence states. The glue has one row per entry point with the states it is allowed in
 * (its begin rule) and turns an Error it returns into MODE_ERROR (FMI 2) or MODE_TERMINATED
 * (FMI 3; its end rule). */
typedef enum {
    MODE_INSTANTIATED = 1 << 0,
    MODE_INITIALIZATION = 1 << 1,
    MODE_STEP = 1 << 2,            /* co-simulation: step mode */
    MODE_EVENT = 1 << 3,           /* model exchange: event mode */
    MODE_CONTINUOUS = 1 << 4,      /* model exchange: continuous-time mode */
    MODE_TERMINATED = 1 << 5,
    MODE_ERROR = 1 << 6,           /* FMI 2 only */
    MODE_FATAL = 1 << 7
} Mode;

#define MODES_INITIALIZED (MODE_STEP | MODE_EVENT | MODE_CONTINUOUS | MODE_TERMINATED)

/* The importer's logger, kept as a generic function pointer (ISO C converts function pointers
 * only to function pointers); the glue's emit casts it back to its FMI type. */
typedef void (*LoggerFunction)(void);
typedef void (*InstanceLogger)(void *environment, LoggerFunction loggerFunction, const char *instanceName,
                               Status status, const char *category, const char *message);

/* The part of an instance that an FMU state saves: plain values only. The model's fields come
 * first (MODEL_DATA_FIELDS, from model_instance.h); variables.h names its members from here. */
typedef struct {
    MODEL_DATA_FIELDS
    double time, startTime;
    double stopTime;      /* the importer's, where stopTimeDefined: no computing past it */
    bool stopTimeDefined;
    bool initialized;     /* exitInitializationMode succeeded since the last reset: the state */
                          /* is the model's own, no longer what the start values give */
    bool outputsValid;
    Mode mode;         /* restored with the state: a state from before initialisation is one */
    InstanceKind kind; /* a state fits only an instance of the same kind */
} InstanceData;

/* The log categories of modelDescription.xml (buildtools/model_description.py LOG_CATEGORIES),
 * as bits of Instance.logCategories: a message goes to the importer's logger only while its
 * category is enabled. */
typedef enum {
    LOG_EVENTS = 1 << 0,         /* "logEvents": what the FMU decided (status OK) */
    LOG_STATUS_WARNING = 1 << 1, /* "logStatusWarning" */
    LOG_STATUS_DISCARD = 1 << 2, /* "logStatusDiscard" */
    LOG_STATUS_ERROR = 1 << 3,   /* "logStatusError" */
    LOG_ALL = (1 << 4) - 1
} LogCategory;

typedef struct {
    InstanceData data;
    int fmiVersion; /* 2 or 3, set by the glue: a serialised state names it */
    unsigned logCategories; /* the LogCategory bits enabled; Reset keeps them */
    char *instanceName;
    void *loggerEnvironment;
    LoggerFunction loggerFunction;
    InstanceLogger emit;
    void *(*allocate)(size_t, size_t);
    void (*freeMemory)(void *);
} Instance;

/* Creation and destruction. allocate/freeMemory may be NULL (calloc/free are used). The
 * instance starts with every log category enabled when loggingOn, none otherwise. */
Instance *instance_new(const char *instanceName, InstanceKind kind, bool loggingOn,
                       void *(*allocate)(size_t, size_t), void (*freeMemory)(void *),
                       InstanceLogger emit, void *loggerEnvironment, LoggerFunction loggerFunction);
void instance_free(Instance *inst);

/* Logging: a message of a category that is not enabled is dropped before it is formatted.
 * Messages never contain '%', so loggers that treat them as a format are safe. */
void instance_log(Instance *inst, Status status, const char *category, const char *format, ...);

/* Call-sequence guard: logs and returns false (and the error status) when the current mode is
 * not in allowedModes. Inline: every FMI call passes it, most of them per communication point. */
bool instance_refuse_call(Instance *inst, const char *function); /* logs; false */
static inline bool instance_allowed(Instance *inst, const char *function, int allowedModes) {
    return (inst->data.mode & allowedModes) || instance_refuse_call(inst, function);
}

/* Two times closer than this are the same instant: 1e-9 of their size (1e-9 s below 1 s). A
 * relative rule, as FMI 2.0.5 section 4.2.2 advises: a master that adds up its step sizes drifts
 * from the exact communication points by rounding, in proportion to the time. */
static inline double instance_time_slack(double time) { return 1e-9 * fmax(1.0, fabs(time)); }

/* fmi2/3SetDebugLogging: loggingOn applies to each of the named categories (to all of them
 * when nCategories is 0); the others stay as they are. Every category must be one of
 * modelDescription.xml's, or nothing changes. */
Status instance_set_debug_logging(Instance *inst, const char *function, bool loggingOn,
                                  size_t nCategories, const char *const categories[]);

/* Whether the instance is of the interface type `wanted`; logs (naming `function`) if not. */
bool instance_kind_is(Instance *inst, InstanceKind wanted, const char *function);

/* A required pointer argument is NULL: logs it and returns the error status. */
Status instance_null_argument(Instance *inst, const char *function, const char *argument);

/* Logs format with detail as an error and returns the error status (which the glue's end rule
 * turns into the Error state, FMI 2, or Terminated, FMI 3). */
Status instance_fail(Instance *inst, const char *format, const char *detail);

/* True when every Real output and local variable of the table (what fmu_model_update_outputs
 * computes) is a finite number. */
bool instance_outputs_finite(const Instance *inst);

/* Brings the cached outputs up to date (fmu_model_update_outputs when they are stale). */
Status instance_refresh_outputs(Instance *inst);

/* ---- the model's side: every model implements these hooks ------------------------------------ */

/* After reset has set every start value: derived values and the initial state. */
void fmu_model_reset(InstanceData *d);
/* A parameter was set: recompute what derives from the parameters. */
void fmu_model_parameters_changed(InstanceData *d);
/* Inputs as they would be after a set: NULL when acceptable, else a static reason. */
const char *fmu_model_check_inputs(const InstanceData *d);
/* The importer defines a tolerance (setupExperiment / enterInitializationMode). */
Status fmu_model_set_tolerance(Instance *inst, double tolerance);
/* Computes the outputs into the instance; logs and returns an error where they are undefined. */
Status fmu_model_update_outputs(Instance *inst);
/* Checks the parameters and prepares stepping; logs (instance_fail) what is wrong. */
Status fmu_model_exit_initialization(Instance *inst);
/* Advances the model from currentTime to tEnd (> currentTime); logs failures. A step that cannot
 * be completed leaves the instance at currentTime and returns STATUS_DISCARD.
 * The glue has checked the arguments and sets the time afterwards. */
Status fmu_model_do_step(Instance *inst, double currentTime, double tEnd);
/* Serialised FMU states have a fixed little-endian layout, the same on every platform. A codec
 * writes (or, when reading, fills) one value at a time; with bytes == NULL it only counts. */
typedef struct {
    unsigned char *bytes;
    size_t size, at;
    bool reading, invalid; /* invalid: read past the end, or a boolean byte not 0 or 1 */
} StateCodec;
void codec_double(StateCodec *codec, double *value); /* IEEE 754 binary64, 8 bytes */
void codec_int(StateCodec *codec, int *value);       /* two's complement, 4 bytes */
void codec_long(StateCodec *codec, long *value);     /* two's complement, 8 bytes */
void codec_bool(StateCodec *codec, bool *value);     /* 0 or 1, 1 byte */
/* The model's part of a serialised state beyond the parameters and inputs of the table (which
 * the glue writes), always in the same order. What it leaves out must follow from the rest
 * (fmu_model_parameters_changed and the outputs are run after reading). */
void fmu_model_state_fields(InstanceData *d, StateCodec *codec);
/* A deserialised state whose table values are in range: NULL if the model's fields are
 * consistent, else a static reason. */
const char *fmu_model_invalid_state(const InstanceData *d);

/* Life cycle. */
Status instance_reset(Instance *inst);
/* Start time, the stop time where the importer defines one (FMI 2.0.5 section 2.1.6, FMI 3.0.2
 * section 2.3.2: computing past it is an error, so a doStep that would end past it is refused;
 * in Model Exchange the importer's integrator evaluates the model where it needs to, CVODE and
 * fmi-sim's Euler method past the stop time too, and the FMU answers) and, where it defines one,
 * the solver tolerance (it replaces solver.tolerance). */
Status instance_setup_experiment(Instance *inst, double startTime, bool toleranceDefined,
                                 double tolerance, bool stopTimeDefined, double stopTime);
Status instance_enter_initialization(Instance *inst);
Status instance_exit_initialization(Instance *inst);
Status instance_terminate(Instance *inst);
/* Model Exchange mode changes. Discrete outputs change only outside continuous-time mode: the
 * model latches them whenever it computes its outputs there, and entering continuous-time mode
 * computes them once more (the values the event iteration ended with). */
Status instance_enter_event_mode(Instance *inst);
Status instance_enter_continuous_time_mode(Instance *inst);

/* Variables by value reference. A get reads n of them in order, brings the cached outputs up to
 * date at most once, and stops with an error (logged) at the first reference that is not a
 * variable of its type. A set changes one variable. */
Status instance_get_reals(Instance *inst, const unsigned *vr, size_t n, double *values);
Status instance_set_real(Instance *inst, unsigned vr, double value);
/* instance_set_real in any call-sequence state, range and input checks included: for trial
 * copies of an instance (finite differences), never for the importer's sets. */
Status instance_trial_set_real(Instance *inst, unsigned vr, double value);
Status instance_get_integers(Instance *inst, const unsigned *vr, size_t n, int *values);
Status instance_set_integer(Instance *inst, unsigned vr, int value);
Status instance_get_booleans(Instance *inst, const unsigned *vr, size_t n, bool *values);
Status instance_set_boolean(Instance *inst, unsigned vr, bool value);

/* Co-simulation. */
Status instance_do_step(Instance *inst, double currentTime, double stepSize);

/* Model exchange (the glue's refusals when MODEL_HAS_MODEL_EXCHANGE is 0). */
Status instance_set_time(Instance *inst, double time);
Status instance_set_states(Instance *inst, const double *states, size_t n);
Status instance_get_states(Instance *inst, double *states, size_t n);
Status instance_get_derivatives(Instance *inst, double *derivatives, size_t n);
Status instance_get_event_indicators(Instance *inst, double *indicators, size_t n);
Status instance_get_nominals(Instance *inst, double *nominals, size_t n);
/* Next time event: the release, while it lies ahead. */
bool instance_next_time_event(const Instance *inst, double *time);

/* Directional derivatives of derivatives/outputs with respect to states and inputs (the glue's
 * refusal when MODEL_HAS_DIRECTIONAL_DERIVATIVES is 0). */
Status instance_directional_derivative(Instance *inst, const unsigned *unknowns, size_t nUnknown,
                                       const unsigned *knowns, size_t nKnown,
                                       const double *seed, double *sensitivity);

/* FMU state: a heap copy of InstanceData, and its serialised form. */
Status instance_get_state(Instance *inst, void **state);
Status instance_set_state(Instance *inst, const void *state);
Status instance_free_state(Instance *inst, void **state);
size_t instance_serialized_size(Instance *inst);
Status instance_serialize(Instance *inst, const void *state, char *buffer, size_t size);
Status instance_deserialize(Instance *inst, const char *buffer, size_t size, void **state);

#endif
