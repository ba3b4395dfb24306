/*
 * fmu_shim.c -- the Linux binary of HeadNeck.fmu (binaries/linux64/HeadNeck.so); the same source,
 * with its HeadNeck names replaced, is the binary of Sled.fmu and Seat.fmu
 * (build/build_crashsim_fmus.py).
 *
 * pythonfmu 0.7.0 ships one generic binary that (a) has undefined Py* symbols and no libpython in
 * NEEDED, so a C host cannot dlopen it, (b) can only return fmi2OK, fmi2Discard (do_step
 * returned False) or fmi2Fatal (any Python exception), and (c) trusts every argument: a
 * resource location it cannot use, an instance name that is not UTF-8, a string value that is
 * not UTF-8 or an FMU state that was already freed crash the host. This shim is compiled by
 * build/build_fmus.py at FMU build time and sits in front of the unchanged pythonfmu binary
 * (binaries/linux64/HeadNeck_pythonfmu.so):
 *
 *   1. On first use, if no Python is in the process yet (C host), it loads the libpython the FMU
 *      was built with, with RTLD_GLOBAL so that extension modules (math, numpy) see its symbols,
 *      and tells the interpreter its home (Py_SetPythonHome) before pythonfmu initialises it.
 *      In a Python host (fmpy, libcosimpy) the host's interpreter is used and nothing is loaded.
 *      Overrides: HEADNECK_FMU_LIBPYTHON (path of libpython), HEADNECK_FMU_PYTHONHOME.
 *   2. fmi2Instantiate validates and normalises its arguments before pythonfmu sees them
 *      (see check_instantiate): instanceName non-empty UTF-8, fmuGUID this FMU's, fmuType
 *      co-simulation, fmuResourceLocation a file URI in any form FMI 2.0 allows (file:///abs,
 *      file:/abs, file://localhost/abs; percent-encoding decoded per RFC 3986) naming the
 *      resources folder of the very extraction this binary was loaded from. pythonfmu then
 *      gets the resolved absolute path. Anything else: NULL, with the reason logged.
 *   3. The FMI 2.0 co-simulation state machine (the standard's table of the calls allowed in
 *      each state, section 4.2.4) is enforced here, in one place for every FMU of the project:
 *      STATE_TABLE below. A call in a state that does not allow it returns fmi2Error with a
 *      message naming the call and the state, and changes nothing.
 *   4. Every component and every FMU state the host holds is registered: a freed or foreign
 *      component or FMU-state pointer is an fmi2Error, never a dereference. Serialized states
 *      carry a header (magic, GUID, state-machine state) checked before Python sees the bytes.
 *   5. It forwards the calls to the pythonfmu binary. The Python slave may call the exported
 *      headneck_fmu_report_status(status) (through ctypes) during a call; the shim then returns
 *      the worst of pythonfmu's status and the reported one. That is how the slave returns
 *      fmi2Error or fmi2Warning, which pythonfmu alone cannot. headneck_fmu_report_fault() says
 *      that the instance cannot go on (a failed initialization, an unexpected exception): the
 *      shim then enters the error state. Any other fmi2Error is a rejected call (a bad argument
 *      or value): the instance stays in its state.
 *   6. It keeps pythonfmu's debug logging on and filters messages itself: warnings, discards,
 *      errors and fatals always reach the host's logger (FMI 2.0 2.1.5); lower ones only when the
 *      host switched logging on (and the category matches, if it gave categories).
 *   7. After a fatal error pythonfmu has released the Python object; the shim then refuses
 *      every further call with fmi2Error instead of letting the host crash.
 *   8. An output fmi2GetReal reports with fmi2OK or fmi2Warning is finite (finite_outputs): a
 *      NaN or infinite output is fmi2Error naming it and the time, whatever produced it.
 *
 * Compile-time defines (set by the build): HN_LIBPYTHON, HN_LIBPYTHON_SONAME, HN_PYTHONHOME,
 * HN_INNER (file name of the pythonfmu binary next to this one), HN_MODEL_ID (modelIdentifier),
 * HN_GUID (the model description's guid; empty: not checked).
 */
#define _GNU_SOURCE
#include <dlfcn.h>
#include <errno.h>
#include <limits.h>
#include <math.h>
#include <pthread.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <sys/stat.h>
#include <wchar.h>

#ifndef HN_LIBPYTHON
#define HN_LIBPYTHON ""
#endif
#ifndef HN_LIBPYTHON_SONAME
#define HN_LIBPYTHON_SONAME ""
#endif
#ifndef HN_PYTHONHOME
#define HN_PYTHONHOME ""
#endif
#ifndef HN_INNER
#define HN_INNER "HeadNeck_pythonfmu.so"
#endif
#ifndef HN_MODEL_ID
#define HN_MODEL_ID "HeadNeck"
#endif
#ifndef HN_GUID
#define HN_GUID ""
#endif
#define FMU_NAME HN_MODEL_ID ".fmu"

#define EXPORT __attribute__((visibility("default")))

/* Messages are cut at their buffer's size on purpose (a path can be 4096 bytes long). */
#pragma GCC diagnostic ignored "-Wformat-truncation"

/* ---- FMI 2.0 types (fmi2TypesPlatform.h / fmi2FunctionTypes.h, standard values) ---------- */
typedef void *fmi2Component;
typedef void *fmi2ComponentEnvironment;
typedef void *fmi2FMUstate;
typedef unsigned int fmi2ValueReference;
typedef double fmi2Real;
typedef int fmi2Integer;
typedef int fmi2Boolean;
typedef char fmi2Char;
typedef const fmi2Char *fmi2String;
typedef char fmi2Byte;
#define fmi2True 1
#define fmi2False 0

typedef enum { fmi2OK, fmi2Warning, fmi2Discard, fmi2Error, fmi2Fatal, fmi2Pending } fmi2Status;
typedef enum { fmi2ModelExchange, fmi2CoSimulation } fmi2Type;
typedef enum { fmi2DoStepStatus, fmi2PendingStatus, fmi2LastSuccessfulTime, fmi2Terminated } fmi2StatusKind;

typedef void (*fmi2CallbackLogger)(fmi2ComponentEnvironment, fmi2String, fmi2Status, fmi2String,
                                   fmi2String, ...);
typedef void *(*fmi2CallbackAllocateMemory)(size_t, size_t);
typedef void (*fmi2CallbackFreeMemory)(void *);
typedef void (*fmi2StepFinished)(fmi2ComponentEnvironment, fmi2Status);
typedef struct {
    fmi2CallbackLogger logger;
    fmi2CallbackAllocateMemory allocateMemory;
    fmi2CallbackFreeMemory freeMemory;
    fmi2StepFinished stepFinished;
    fmi2ComponentEnvironment componentEnvironment;
} fmi2CallbackFunctions;

/* ---- the inner (pythonfmu) function table ------------------------------------------------- */
typedef struct {
    fmi2Component (*Instantiate)(fmi2String, fmi2Type, fmi2String, fmi2String,
                                 const fmi2CallbackFunctions *, fmi2Boolean, fmi2Boolean);
    void (*FreeInstance)(fmi2Component);
    fmi2Status (*SetupExperiment)(fmi2Component, fmi2Boolean, fmi2Real, fmi2Real, fmi2Boolean,
                                  fmi2Real);
    fmi2Status (*EnterInitializationMode)(fmi2Component);
    fmi2Status (*ExitInitializationMode)(fmi2Component);
    fmi2Status (*Terminate)(fmi2Component);
    fmi2Status (*Reset)(fmi2Component);
    fmi2Status (*GetReal)(fmi2Component, const fmi2ValueReference[], size_t, fmi2Real[]);
    fmi2Status (*GetInteger)(fmi2Component, const fmi2ValueReference[], size_t, fmi2Integer[]);
    fmi2Status (*GetBoolean)(fmi2Component, const fmi2ValueReference[], size_t, fmi2Boolean[]);
    fmi2Status (*GetString)(fmi2Component, const fmi2ValueReference[], size_t, fmi2String[]);
    fmi2Status (*SetReal)(fmi2Component, const fmi2ValueReference[], size_t, const fmi2Real[]);
    fmi2Status (*SetInteger)(fmi2Component, const fmi2ValueReference[], size_t,
                             const fmi2Integer[]);
    fmi2Status (*SetBoolean)(fmi2Component, const fmi2ValueReference[], size_t,
                             const fmi2Boolean[]);
    fmi2Status (*SetString)(fmi2Component, const fmi2ValueReference[], size_t, const fmi2String[]);
    fmi2Status (*GetFMUstate)(fmi2Component, fmi2FMUstate *);
    fmi2Status (*SetFMUstate)(fmi2Component, fmi2FMUstate);
    fmi2Status (*FreeFMUstate)(fmi2Component, fmi2FMUstate *);
    fmi2Status (*SerializedFMUstateSize)(fmi2Component, fmi2FMUstate, size_t *);
    fmi2Status (*SerializeFMUstate)(fmi2Component, fmi2FMUstate, fmi2Byte[], size_t);
    fmi2Status (*DeSerializeFMUstate)(fmi2Component, const fmi2Byte[], size_t, fmi2FMUstate *);
    fmi2Status (*DoStep)(fmi2Component, fmi2Real, fmi2Real, fmi2Boolean);
} Inner;

static Inner inner;
static void *inner_handle = NULL;
static char load_error[2048] = "";
static pthread_once_t load_once = PTHREAD_ONCE_INIT;

/* Bounds on array arguments: pythonfmu builds Python lists of nvr items with int indices. */
#define MAX_NVR (1u << 24)
#define MAX_CATEGORIES 1024

/* ---- the FMI 2.0 co-simulation state machine ------------------------------------------------
 * States (FMI 2.0.x section 4.2.4). stepInProgress and stepCanceled are never entered: fmi2DoStep
 * always completes synchronously (it never returns fmi2Pending). */
enum {
    S_INSTANTIATED = 1 << 0,
    S_INIT = 1 << 1,
    S_STEP_COMPLETE = 1 << 2,
    S_STEP_IN_PROGRESS = 1 << 3,
    S_STEP_FAILED = 1 << 4,
    S_STEP_CANCELED = 1 << 5,
    S_TERMINATED = 1 << 6,
    S_ERROR = 1 << 7,
    S_FATAL = 1 << 8,
};
#define N_STATES 9
static const char *const STATE_NAMES[N_STATES] = {
    "instantiated", "initializationMode", "stepComplete", "stepInProgress", "stepFailed",
    "stepCanceled", "terminated", "error", "fatal"};

static const char *state_name(int s)
{
    for (int i = 0; i < N_STATES; i++)
        if (s == (1 << i)) return STATE_NAMES[i];
    return "?";
}

#define S_ALL_BUT_FATAL (S_INSTANTIATED | S_INIT | S_STEP_COMPLETE | S_STEP_IN_PROGRESS | \
                         S_STEP_FAILED | S_STEP_CANCELED | S_TERMINATED | S_ERROR)
#define S_LIVE (S_INSTANTIATED | S_INIT | S_STEP_COMPLETE | S_STEP_FAILED | S_STEP_CANCELED | \
                S_TERMINATED | S_ERROR)
#define S_GET (S_INIT | S_STEP_COMPLETE | S_STEP_FAILED | S_STEP_CANCELED | S_TERMINATED | S_ERROR)
#define S_SET (S_INSTANTIATED | S_INIT | S_STEP_COMPLETE)
#define S_STATUS (S_STEP_COMPLETE | S_STEP_IN_PROGRESS | S_STEP_FAILED | S_TERMINATED)

/* The table: for each call, the states in which the standard allows it, and those in which this
 * FMU accepts it. The two differ only where noted (the `extra` column):
 *  - fmi2DoStep and the setters also in stepFailed: a discarded step (fmi2Discard) restores the
 *    state of the step's start, so the host may retry from lastSuccessfulTime (with other
 *    inputs or a smaller step) without fmi2SetFMUstate;
 *  - fmi2FreeInstance also in fatal (it only releases memory; the host must be able to call it).
 * build/build_fmus.py reads this table from the compiled binary (headneck_fmu_state_table) to
 * write documentation/index.html; tests/test_fmu_safety.py checks it against the standard. */
typedef enum {
    C_SetDebugLogging, C_FreeInstance, C_SetupExperiment, C_EnterInitializationMode,
    C_ExitInitializationMode, C_Terminate, C_Reset, C_GetReal, C_GetInteger, C_GetBoolean,
    C_GetString, C_SetReal, C_SetInteger, C_SetBoolean, C_SetString, C_GetFMUstate,
    C_SetFMUstate, C_FreeFMUstate, C_SerializedFMUstateSize, C_SerializeFMUstate,
    C_DeSerializeFMUstate, C_GetDirectionalDerivative, C_SetRealInputDerivatives,
    C_GetRealOutputDerivatives, C_DoStep, C_CancelStep, C_GetStatus, C_GetRealStatus,
    C_GetIntegerStatus, C_GetBooleanStatus, C_GetStringStatus, N_CALLS
} Call;

typedef struct {
    const char *name;
    unsigned standard;
    unsigned extra;
} TableRow;

static const TableRow STATE_TABLE[N_CALLS] = {
    [C_SetDebugLogging] = {"fmi2SetDebugLogging", S_ALL_BUT_FATAL, 0},
    [C_FreeInstance] = {"fmi2FreeInstance", S_LIVE, S_STEP_IN_PROGRESS | S_FATAL},
    [C_SetupExperiment] = {"fmi2SetupExperiment", S_INSTANTIATED, 0},
    [C_EnterInitializationMode] = {"fmi2EnterInitializationMode", S_INSTANTIATED, 0},
    [C_ExitInitializationMode] = {"fmi2ExitInitializationMode", S_INIT, 0},
    [C_Terminate] = {"fmi2Terminate", S_STEP_COMPLETE | S_STEP_FAILED, 0},
    [C_Reset] = {"fmi2Reset", S_LIVE, 0},
    [C_GetReal] = {"fmi2GetReal", S_GET, 0},
    [C_GetInteger] = {"fmi2GetInteger", S_GET, 0},
    [C_GetBoolean] = {"fmi2GetBoolean", S_GET, 0},
    [C_GetString] = {"fmi2GetString", S_GET, 0},
    [C_SetReal] = {"fmi2SetReal", S_SET, S_STEP_FAILED},
    [C_SetInteger] = {"fmi2SetInteger", S_SET, S_STEP_FAILED},
    [C_SetBoolean] = {"fmi2SetBoolean", S_SET, S_STEP_FAILED},
    [C_SetString] = {"fmi2SetString", S_SET, S_STEP_FAILED},
    [C_GetFMUstate] = {"fmi2GetFMUstate", S_LIVE, 0},
    [C_SetFMUstate] = {"fmi2SetFMUstate", S_LIVE, 0},
    [C_FreeFMUstate] = {"fmi2FreeFMUstate", S_LIVE, 0},
    [C_SerializedFMUstateSize] = {"fmi2SerializedFMUstateSize", S_LIVE, 0},
    [C_SerializeFMUstate] = {"fmi2SerializeFMUstate", S_LIVE, 0},
    [C_DeSerializeFMUstate] = {"fmi2DeSerializeFMUstate", S_LIVE, 0},
    [C_GetDirectionalDerivative] = {"fmi2GetDirectionalDerivative", S_GET, 0},
    [C_SetRealInputDerivatives] = {"fmi2SetRealInputDerivatives", S_SET, 0},
    [C_GetRealOutputDerivatives] = {"fmi2GetRealOutputDerivatives",
                                    S_STEP_COMPLETE | S_STEP_FAILED | S_STEP_CANCELED |
                                        S_TERMINATED | S_ERROR, 0},
    [C_DoStep] = {"fmi2DoStep", S_STEP_COMPLETE, S_STEP_FAILED},
    [C_CancelStep] = {"fmi2CancelStep", S_STEP_IN_PROGRESS, 0},
    [C_GetStatus] = {"fmi2GetStatus", S_STATUS, 0},
    [C_GetRealStatus] = {"fmi2GetRealStatus", S_STATUS, 0},
    [C_GetIntegerStatus] = {"fmi2GetIntegerStatus", S_STATUS, 0},
    [C_GetBooleanStatus] = {"fmi2GetBooleanStatus", S_STATUS, 0},
    [C_GetStringStatus] = {"fmi2GetStringStatus", S_STATUS, 0},
};

/* Row i of the table (for the documentation and the tests); 0 past the end. */
EXPORT int headneck_fmu_state_table(int i, const char **name, unsigned *standard, unsigned *accepted)
{
    if (i < 0 || i >= N_CALLS) return 0;
    if (name) *name = STATE_TABLE[i].name;
    if (standard) *standard = STATE_TABLE[i].standard;
    if (accepted) *accepted = STATE_TABLE[i].standard | STATE_TABLE[i].extra;
    return 1;
}

/* Name of state bit i (0 .. 8), NULL past the end. */
EXPORT const char *headneck_fmu_state_name(int i)
{
    return (i >= 0 && i < N_STATES) ? STATE_NAMES[i] : NULL;
}

/* ---- status reporting from the Python slave ------------------------------------------------
 * Per thread: pythonfmu runs the Python code synchronously in the calling thread. */
static __thread int reported_status = fmi2OK;
static __thread int reported_fault = 0;
static __thread char reported_message[2048];

EXPORT void headneck_fmu_report_status(int status)
{
    if (status > reported_status && status <= fmi2Fatal) reported_status = status;
}

/* The current call leaves the instance unusable (failed initialization, unexpected exception,
 * half-restored state): the shim returns fmi2Error and enters the error state. */
EXPORT void headneck_fmu_report_fault(void)
{
    headneck_fmu_report_status(fmi2Error);
    reported_fault = 1;
}

/* For code that runs without an instance (pythonfmu calls the state (de)serialisation on the
 * class): the shim logs the message on the instance whose call is in progress. */
EXPORT void headneck_fmu_report_message(int status, const char *message)
{
    headneck_fmu_report_status(status);
    if (message != NULL) snprintf(reported_message, sizeof reported_message, "%s", message);
}

/* 2: this shim (state machine, registries, fault reporting) is in front of pythonfmu. */
EXPORT int headneck_fmu_shim_version(void) { return 2; }

/* 1 when this shim started the interpreter (a C host): the slave then puts the site-packages
 * of the build environment first on sys.path. */
static int embedded_python = 0;
EXPORT int headneck_fmu_embedded_python(void) { return embedded_python; }

static void set_error(const char *what, const char *detail)
{
    snprintf(load_error, sizeof load_error, "%s%s%s", what, detail ? ": " : "", detail ? detail : "");
}

static void load_python_if_needed(void)
{
    if (dlsym(RTLD_DEFAULT, "Py_IsInitialized") != NULL) return; /* a Python host: use its interpreter */

    const char *env = getenv("HEADNECK_FMU_LIBPYTHON");
    const char *candidates[3] = {env, HN_LIBPYTHON, HN_LIBPYTHON_SONAME};
    void *h = NULL;
    char errors[1024] = "";
    for (int i = 0; i < 3 && h == NULL; i++) {
        if (candidates[i] == NULL || candidates[i][0] == '\0') continue;
        h = dlopen(candidates[i], RTLD_NOW | RTLD_GLOBAL);
        if (h == NULL) {
            size_t n = strlen(errors);
            snprintf(errors + n, sizeof errors - n, "%s%s", n ? "; " : "", dlerror());
        }
    }
    if (h == NULL) {
        set_error(FMU_NAME ": cannot load libpython (set HEADNECK_FMU_LIBPYTHON to its path)",
                  errors[0] ? errors : "no candidate");
        return;
    }
    /* Tell the embedded interpreter where its standard library is, unless the user did. */
    const char *home = getenv("HEADNECK_FMU_PYTHONHOME");
    if (home == NULL || home[0] == '\0') home = getenv("PYTHONHOME") ? NULL : HN_PYTHONHOME;
    int (*is_init)(void) = (int (*)(void))dlsym(h, "Py_IsInitialized");
    if (home != NULL && home[0] != '\0' && is_init != NULL && !is_init()) {
        void (*set_home)(const wchar_t *) = (void (*)(const wchar_t *))dlsym(h, "Py_SetPythonHome");
        static wchar_t whome[4096];
        if (set_home != NULL && mbstowcs(whome, home, 4095) != (size_t)-1) {
            whome[4095] = L'\0';
            set_home(whome);
        } else {
            setenv("PYTHONHOME", home, 0);
        }
    }
    /* Start the interpreter here rather than in pythonfmu: without signal handlers (a C host
     * keeps its own SIGINT), and never finalised, so no Python or extension-module teardown
     * runs inside the host's exit (pythonfmu finalises only an interpreter it started). */
    void (*init_ex)(int) = (void (*)(int))dlsym(h, "Py_InitializeEx");
    void *(*save_thread)(void) = (void *(*)(void))dlsym(h, "PyEval_SaveThread");
    if (is_init != NULL && init_ex != NULL && save_thread != NULL && !is_init()) {
        init_ex(0);
        if (!is_init()) {
            set_error(FMU_NAME ": the embedded Python interpreter failed to start", NULL);
            return;
        }
        save_thread(); /* release the GIL: pythonfmu takes it with PyGILState_Ensure per call */
        embedded_python = 1;
    }
}

/* pythonfmu 0.7.0 keeps its PyState in a static shared_ptr and resets it from a library
 * destructor (onLibraryUnload). When the library is still loaded at process exit, exit() first
 * runs the shared_ptr's static destructor and then the library destructor resets the destroyed
 * shared_ptr again: a double delete that corrupts the heap (seen as an abort in a later fini).
 * Resetting it ourselves from an atexit handler registered after pythonfmu's statics (so it runs
 * before them) leaves both later steps with an empty pointer. */
static void release_pythonfmu_state(void)
{
    if (inner_handle == NULL) return;
    void (*fin)(void) = (void (*)(void))dlsym(inner_handle, "finalizePythonInterpreter");
    if (fin != NULL) fin();
}

/* This binary's own path (dladdr) and file identity. */
static char self_path[PATH_MAX] = "";
static struct stat self_stat;
static int self_stat_ok = 0;

static void load_inner(void)
{
    Dl_info info;
    if (!dladdr((void *)&headneck_fmu_report_status, &info) || info.dli_fname == NULL) {
        set_error(FMU_NAME ": cannot locate its own binary", dlerror());
        return;
    }
    snprintf(self_path, sizeof self_path, "%s", info.dli_fname);
    self_stat_ok = stat(self_path, &self_stat) == 0;

    load_python_if_needed();
    if (load_error[0]) return;

    char path[PATH_MAX + 64];
    snprintf(path, sizeof path, "%s", self_path);
    char *slash = strrchr(path, '/');
    size_t dir_len = slash ? (size_t)(slash - path + 1) : 0;
    snprintf(path + dir_len, sizeof path - dir_len, "%s", HN_INNER);

    inner_handle = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    if (inner_handle == NULL) {
        set_error(FMU_NAME ": cannot load the pythonfmu binary", dlerror());
        return;
    }
#define LOAD(name)                                                                     \
    do {                                                                               \
        *(void **)(&inner.name) = dlsym(inner_handle, "fmi2" #name);                   \
        if (inner.name == NULL) {                                                      \
            set_error(FMU_NAME ": pythonfmu binary lacks fmi2" #name, dlerror());      \
            return;                                                                    \
        }                                                                              \
    } while (0)
    LOAD(Instantiate); LOAD(FreeInstance); LOAD(SetupExperiment);
    LOAD(EnterInitializationMode); LOAD(ExitInitializationMode); LOAD(Terminate); LOAD(Reset);
    LOAD(GetReal); LOAD(GetInteger); LOAD(GetBoolean); LOAD(GetString);
    LOAD(SetReal); LOAD(SetInteger); LOAD(SetBoolean); LOAD(SetString);
    LOAD(GetFMUstate); LOAD(SetFMUstate); LOAD(FreeFMUstate);
    LOAD(SerializedFMUstateSize); LOAD(SerializeFMUstate); LOAD(DeSerializeFMUstate);
    LOAD(DoStep);
#undef LOAD
    atexit(release_pythonfmu_state);
}

/* ---- fast path ------------------------------------------------------------------------------
 * The Python slave may attach a shared block to its instance (headneck_fmu_attach): the inputs
 * (value references 0 .. n_in-1) and the outputs (out_vr0 .. out_vr0+n_out-1). While the slave
 * sets the flags, fmi2SetReal of finite inputs and fmi2GetReal of outputs are served here in C,
 * without entering Python; anything else (a NaN, a parameter, another variable, outputs during
 * initialisation) goes to the slave as before. The slave reads the inputs at fmi2DoStep and
 * writes the outputs after it, so the semantics are those of the Python path. */
typedef struct {
    int in_fast;   /* set by the slave: finite inputs may be stored here */
    int out_valid; /* set by the slave: out[] holds the current outputs */
    int n_in, out_vr0, n_out;
    double *in, *out;
} Fast;

/* ---- the component the host sees ----------------------------------------------------------- */
typedef struct Comp {
    Fast *fast;
    fmi2Component inner;
    fmi2CallbackFunctions host;    /* the host's callbacks */
    fmi2CallbackFunctions wrapped; /* what pythonfmu gets: our logger, our environment */
    char *instance_name;
    char *resources;               /* resolved absolute path of the resources folder */
    int logging_on;
    size_t n_categories;
    char **categories;
    int state;                     /* one S_* bit */
    double start_time;             /* fmi2SetupExperiment's startTime */
    double last_time;              /* fmi2LastSuccessfulTime */
    int wants_terminate;           /* fmi2Terminated: after a discarded step */
    char last_error[512];          /* the last error message logged during the current call */
    char error_reason[512];        /* why the instance is in the error state */
    struct Comp *next;             /* registry of live components */
} Comp;

/* The component whose call is in progress in this thread (the slave attaches to it); NULL
 * outside calls, so a slave running without this shim never attaches to a stale component. */
static __thread Comp *current_comp = NULL;

/* ---- registries of live components and FMU states ------------------------------------------ */
static pthread_mutex_t registry_lock = PTHREAD_MUTEX_INITIALIZER;
static Comp *live_comps = NULL;

typedef struct State {
    Comp *owner;
    fmi2FMUstate inner;      /* pythonfmu's (a PyObject*) */
    int state;               /* the state-machine state it was taken in */
    double start_time, last_time;
    int wants_terminate;
    size_t inner_size;       /* cached serialized size of inner (0: not yet known) */
    struct State *next;
} State;
static State *live_states = NULL;

static int comp_is_live(const Comp *c)
{
    int found = 0;
    pthread_mutex_lock(&registry_lock);
    for (Comp *p = live_comps; p != NULL; p = p->next)
        if (p == c) { found = 1; break; }
    pthread_mutex_unlock(&registry_lock);
    return found;
}

static void comp_register(Comp *c)
{
    pthread_mutex_lock(&registry_lock);
    c->next = live_comps;
    live_comps = c;
    pthread_mutex_unlock(&registry_lock);
}

static void comp_unregister(Comp *c)
{
    pthread_mutex_lock(&registry_lock);
    for (Comp **p = &live_comps; *p != NULL; p = &(*p)->next)
        if (*p == c) { *p = c->next; break; }
    pthread_mutex_unlock(&registry_lock);
}

/* The registered state s, or NULL; *foreign = 1 if it is live but belongs to another instance. */
static State *state_lookup(const Comp *c, const void *s, int *foreign)
{
    State *found = NULL;
    *foreign = 0;
    pthread_mutex_lock(&registry_lock);
    for (State *p = live_states; p != NULL; p = p->next)
        if ((void *)p == s) {
            if (p->owner == c) found = p;
            else *foreign = 1;
            break;
        }
    pthread_mutex_unlock(&registry_lock);
    return found;
}

static State *state_new(Comp *c, fmi2FMUstate in)
{
    State *s = calloc(1, sizeof *s);
    if (s == NULL) return NULL;
    s->owner = c;
    s->inner = in;
    s->state = c->state;
    s->start_time = c->start_time;
    s->last_time = c->last_time;
    s->wants_terminate = c->wants_terminate;
    pthread_mutex_lock(&registry_lock);
    s->next = live_states;
    live_states = s;
    pthread_mutex_unlock(&registry_lock);
    return s;
}

static void state_unregister(State *s)
{
    pthread_mutex_lock(&registry_lock);
    for (State **p = &live_states; *p != NULL; p = &(*p)->next)
        if (*p == s) { *p = s->next; break; }
    pthread_mutex_unlock(&registry_lock);
}

/* Detach every state of c (at fmi2FreeInstance); returns them as a list. */
static State *states_of(Comp *c)
{
    State *mine = NULL;
    pthread_mutex_lock(&registry_lock);
    for (State **p = &live_states; *p != NULL;) {
        State *s = *p;
        if (s->owner == c) {
            *p = s->next;
            s->next = mine;
            mine = s;
        } else {
            p = &s->next;
        }
    }
    pthread_mutex_unlock(&registry_lock);
    return mine;
}

/* ---- text helpers ---------------------------------------------------------------------------- */
/* 1 if s is valid UTF-8 (RFC 3629: no overlong forms, no surrogates, at most U+10FFFF). */
static int valid_utf8(const char *str)
{
    const unsigned char *s = (const unsigned char *)str;
    while (*s) {
        unsigned c = *s++;
        if (c < 0x80) continue;
        int n;
        unsigned cp;
        if (c >= 0xC2 && c <= 0xDF) { n = 1; cp = c & 0x1F; }
        else if (c >= 0xE0 && c <= 0xEF) { n = 2; cp = c & 0x0F; }
        else if (c >= 0xF0 && c <= 0xF4) { n = 3; cp = c & 0x07; }
        else return 0;
        for (int i = 0; i < n; i++, s++) {
            if ((*s & 0xC0) != 0x80) return 0;
            cp = (cp << 6) | (*s & 0x3F);
        }
        if (n == 2 && (cp < 0x800 || (cp >= 0xD800 && cp <= 0xDFFF))) return 0;
        if (n == 3 && (cp < 0x10000 || cp > 0x10FFFF)) return 0;
    }
    return 1;
}

/* A printable copy of untrusted text for messages: bytes outside printable ASCII as \xNN,
 * at most max_out - 1 characters. */
static void printable(char *out, size_t max_out, const char *in)
{
    size_t k = 0;
    if (max_out == 0) return;
    if (in == NULL) {
        snprintf(out, max_out, "(null)");
        return;
    }
    for (const unsigned char *p = (const unsigned char *)in; *p && k + 5 < max_out; p++) {
        if (*p >= 0x20 && *p < 0x7F) out[k++] = (char)*p;
        else k += (size_t)snprintf(out + k, max_out - k, "\\x%02X", *p);
    }
    out[k] = '\0';
}

/* ---- variable names (for messages): read lazily from ../modelDescription.xml -------------- */
typedef struct { unsigned vr; char *name; int output; } VarName;
static VarName *var_names = NULL;
static size_t n_var_names = 0;
static int var_names_loaded = 0;

static char *xml_attr(const char *tag, size_t tag_len, const char *attr)
{
    size_t alen = strlen(attr);
    for (const char *p = tag; p + alen + 2 < tag + tag_len; p++) {
        if ((p == tag || p[-1] == ' ' || p[-1] == '\n' || p[-1] == '\t') &&
            strncmp(p, attr, alen) == 0 && p[alen] == '=' && p[alen + 1] == '"') {
            const char *v = p + alen + 2, *e = memchr(v, '"', (size_t)(tag + tag_len - v));
            if (e == NULL) return NULL;
            char *out = malloc((size_t)(e - v) + 1), *o = out;
            if (out == NULL) return NULL;
            for (const char *q = v; q < e; q++) { /* the five predefined entities */
                if (*q == '&') {
                    static const struct { const char *e; char c; } ents[] = {
                        {"&amp;", '&'}, {"&lt;", '<'}, {"&gt;", '>'}, {"&quot;", '"'}, {"&apos;", '\''}};
                    int done = 0;
                    for (size_t k = 0; k < 5 && !done; k++) {
                        size_t el = strlen(ents[k].e);
                        if ((size_t)(e - q) >= el && strncmp(q, ents[k].e, el) == 0) {
                            *o++ = ents[k].c;
                            q += el - 1;
                            done = 1;
                        }
                    }
                    if (!done) *o++ = *q;
                } else {
                    *o++ = *q;
                }
            }
            *o = '\0';
            return out;
        }
    }
    return NULL;
}

static void load_var_names(const Comp *c)
{
    if (var_names_loaded || c->resources == NULL) return;
    var_names_loaded = 1;
    char path[PATH_MAX + 64];
    snprintf(path, sizeof path, "%s/../modelDescription.xml", c->resources);
    FILE *f = fopen(path, "rb");
    if (f == NULL) return;
    char *text = NULL;
    size_t n = 0, cap = 0;
    for (;;) {
        if (n + 65536 + 1 > cap) {
            cap = cap ? 2 * cap : 262144;
            if (cap > (64u << 20)) break;
            char *t = realloc(text, cap);
            if (t == NULL) break;
            text = t;
        }
        size_t r = fread(text + n, 1, 65536, f);
        n += r;
        if (r == 0) break;
    }
    fclose(f);
    if (text == NULL) return;
    text[n] = '\0';
    size_t cap_v = 0;
    for (const char *p = strstr(text, "<ScalarVariable"); p != NULL; p = strstr(p + 1, "<ScalarVariable")) {
        const char *end = strchr(p, '>');
        if (end == NULL) break;
        char *name = xml_attr(p, (size_t)(end - p), "name");
        char *vr = xml_attr(p, (size_t)(end - p), "valueReference");
        char *causality = xml_attr(p, (size_t)(end - p), "causality");
        int output = causality != NULL && strcmp(causality, "output") == 0;
        free(causality);
        if (name != NULL && vr != NULL) {
            if (n_var_names == cap_v) {
                cap_v = cap_v ? 2 * cap_v : 128;
                VarName *t = realloc(var_names, cap_v * sizeof *t);
                if (t == NULL) { free(name); free(vr); break; }
                var_names = t;
            }
            var_names[n_var_names].vr = (unsigned)strtoul(vr, NULL, 10);
            var_names[n_var_names].name = name;
            var_names[n_var_names].output = output;
            n_var_names++;
        } else {
            free(name);
        }
        free(vr);
    }
    free(text);
}

/* "valueReference 7 (name)" or "valueReference 7 (no such variable)". */
static void describe_vr(const Comp *c, fmi2ValueReference vr, char *out, size_t n)
{
    pthread_mutex_lock(&registry_lock);
    load_var_names(c);
    const char *name = NULL;
    for (size_t i = 0; i < n_var_names; i++)
        if (var_names[i].vr == vr) { name = var_names[i].name; break; }
    snprintf(out, n, "valueReference %u (%s)", vr, name ? name : "no such variable");
    pthread_mutex_unlock(&registry_lock);
}

/* 1 unless vr is known (from the model description) not to be an output. */
static int maybe_output(const Comp *c, fmi2ValueReference vr)
{
    int out = 1;
    pthread_mutex_lock(&registry_lock);
    load_var_names(c);
    for (size_t i = 0; i < n_var_names; i++)
        if (var_names[i].vr == vr) { out = var_names[i].output; break; }
    pthread_mutex_unlock(&registry_lock);
    return out;
}

/* ---- logging ---------------------------------------------------------------------------------- */
static void free_fast(Comp *c)
{
    if (c->fast == NULL) return;
    free(c->fast->in);
    free(c->fast->out);
    free(c->fast);
    c->fast = NULL;
}

static void free_categories(Comp *c)
{
    for (size_t i = 0; i < c->n_categories; i++) free(c->categories[i]);
    free(c->categories);
    c->categories = NULL;
    c->n_categories = 0;
}

static int category_enabled(const Comp *c, const char *category)
{
    if (!c->logging_on) return 0;
    if (c->n_categories == 0) return 1;
    for (size_t i = 0; i < c->n_categories; i++) {
        if (strcmp(c->categories[i], "logAll") == 0) return 1;
        if (category != NULL && strcmp(c->categories[i], category) == 0) return 1;
    }
    return 0;
}

static void host_log(Comp *c, fmi2Status status, const char *category, const char *message)
{
    if (status >= fmi2Error) snprintf(c->last_error, sizeof c->last_error, "%s", message);
    if (c->host.logger == NULL) return;
    const char *name = c->instance_name ? c->instance_name : "?";
    /* Hosts may treat the message as a printf format: escape '%'. */
    if (strchr(message, '%') == NULL) {
        c->host.logger(c->host.componentEnvironment, name, status, category, message);
        return;
    }
    size_t n = strlen(message);
    char *escaped = malloc(2 * n + 1);
    if (escaped == NULL) return;
    char *p = escaped;
    for (const char *q = message; *q; q++) {
        if (*q == '%') *p++ = '%';
        *p++ = *q;
    }
    *p = '\0';
    c->host.logger(c->host.componentEnvironment, name, status, category, escaped);
    free(escaped);
}

static void host_logf(Comp *c, fmi2Status status, const char *fmt, ...)
    __attribute__((format(printf, 3, 4)));

static const char *status_category(int status)
{
    switch (status) {
    case fmi2Warning: return "logStatusWarning";
    case fmi2Discard: return "logStatusDiscard";
    case fmi2Error: return "logStatusError";
    case fmi2Fatal: return "logStatusFatal";
    default: return "logAll";
    }
}

static void host_logf(Comp *c, fmi2Status status, const char *fmt, ...)
{
    char buf[2048];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(buf, sizeof buf, fmt, ap);
    va_end(ap);
    host_log(c, status, status_category(status), buf);
}

static void shim_logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status,
                        fmi2String category, fmi2String message, ...)
{
    (void)name;
    Comp *c = (Comp *)env;
    if (c == NULL || message == NULL) return;
    if (status < fmi2Warning && !category_enabled(c, category)) return;
    host_log(c, status, category ? category : "logAll", message);
}

/* ---- entering and leaving a call ---------------------------------------------------------- */
static void enter_error_state(Comp *c, const char *call)
{
    if (c->state == S_ERROR || c->state == S_FATAL) return;
    snprintf(c->error_reason, sizeof c->error_reason, "at %s: %s", call,
             c->last_error[0] ? c->last_error : "error");
    c->state = S_ERROR;
    if (c->fast != NULL) { /* every later access goes through the slave, which refuses */
        c->fast->in_fast = 0;
        c->fast->out_valid = 0;
    }
}

/* The hint that follows "X is not allowed in state S". */
static const char *state_hint(const Comp *c, Call call)
{
    switch (c->state) {
    case S_INSTANTIATED:
        return call == C_ExitInitializationMode ? "call fmi2EnterInitializationMode first"
                                                : "initialize first (fmi2EnterInitializationMode, "
                                                  "fmi2ExitInitializationMode)";
    case S_INIT: return "finish initialization first (fmi2ExitInitializationMode)";
    case S_STEP_COMPLETE:
    case S_STEP_FAILED:
        return "the simulation is running: fmi2Reset starts over";
    case S_TERMINATED: return "the instance was terminated: fmi2Reset or fmi2FreeInstance";
    case S_ERROR:
        return "allowed: fmi2Get*, the FMU-state functions (fmi2SetFMUstate restores an earlier "
               "state), fmi2Reset, fmi2FreeInstance";
    default: return "only fmi2FreeInstance";
    }
}

/* Common entry: c live, not fatal, call allowed in its state. Returns 0 (and logs) if not. */
static int enter_call(Comp *c, Call call)
{
    reported_status = fmi2OK;
    reported_fault = 0;
    reported_message[0] = '\0';
    c->last_error[0] = '\0';
    const TableRow *row = &STATE_TABLE[call];
    if (!((row->standard | row->extra) & (unsigned)c->state)) {
        if (c->state == S_FATAL) {
            host_logf(c, fmi2Error, "%s: not allowed in state fatal: the instance had a fatal "
                      "error; only fmi2FreeInstance is allowed", row->name);
        } else if (c->state == S_ERROR) {
            host_logf(c, fmi2Error, "%s: not allowed in state error (entered %s); %s",
                      row->name, c->error_reason, state_hint(c, call));
        } else {
            host_logf(c, fmi2Error, "%s: not allowed in state %s (%s)", row->name,
                      state_name(c->state), state_hint(c, call));
        }
        return 0;
    }
    current_comp = c;
    return 1;
}

/* Common exit for calls that reached the slave: the worst of pythonfmu's status and the
 * reported one; a fault enters the error state, a fatal the fatal state. */
static fmi2Status finish(Comp *c, Call call, fmi2Status status)
{
    if (status != fmi2Pending && reported_status > (int)status) status = (fmi2Status)reported_status;
    if (reported_message[0]) {
        host_log(c, (fmi2Status)reported_status, status_category(reported_status), reported_message);
        reported_message[0] = '\0';
    }
    reported_status = fmi2OK;
    current_comp = NULL;
    if (status == fmi2Fatal) {
        c->state = S_FATAL;
    } else if (reported_fault) {
        enter_error_state(c, STATE_TABLE[call].name);
    }
    reported_fault = 0;
    return status;
}

/* A call rejected by the shim itself: logged, fmi2Error, no change of state. */
static fmi2Status reject(Comp *c, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
static fmi2Status reject(Comp *c, const char *fmt, ...)
{
    char buf[2048];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(buf, sizeof buf, fmt, ap);
    va_end(ap);
    host_log(c, fmi2Error, "logStatusError", buf);
    current_comp = NULL;
    return fmi2Error;
}

#define BEGIN(comp_, call_)                                                    \
    Comp *c = (Comp *)(comp_);                                                 \
    if (c == NULL || !comp_is_live(c)) return fmi2Error;                       \
    if (!enter_call(c, call_)) return fmi2Error;

/* ---- fast path attach (called by the slave during a call) ---------------------------------- */
EXPORT void *headneck_fmu_attach(int n_in, int out_vr0, int n_out)
{
    Comp *c = current_comp;
    if (c == NULL || n_in < 0 || n_out < 0 || out_vr0 < n_in) return NULL;
    Fast *f = c->fast;
    if (f != NULL && (f->n_in != n_in || f->n_out != n_out || f->out_vr0 != out_vr0)) {
        free_fast(c);
        f = NULL;
    }
    if (f == NULL) {
        f = calloc(1, sizeof *f);
        if (f == NULL) return NULL;
        f->in = calloc(n_in > 0 ? n_in : 1, sizeof(double));
        f->out = calloc(n_out > 0 ? n_out : 1, sizeof(double));
        if (f->in == NULL || f->out == NULL) {
            free(f->in);
            free(f->out);
            free(f);
            return NULL;
        }
        f->n_in = n_in;
        f->out_vr0 = out_vr0;
        f->n_out = n_out;
        c->fast = f;
    }
    f->in_fast = 0;
    f->out_valid = 0;
    return f;
}

/* ---- fmi2Instantiate's arguments ------------------------------------------------------------ */
static int hexval(char ch)
{
    if (ch >= '0' && ch <= '9') return ch - '0';
    if (ch >= 'a' && ch <= 'f') return ch - 'a' + 10;
    if (ch >= 'A' && ch <= 'F') return ch - 'A' + 10;
    return -1;
}

/* fmuResourceLocation -> the absolute, resolved path of an existing folder, or an error
 * message in err. FMI 2.0 (fmi2Instantiate): a URI per RFC 3986 with the file scheme, absolute
 * path, with or without the authority component: file:///abs, file:/abs, file://localhost/abs;
 * the scheme and "localhost" in any letter case; %XX escapes decoded. */
static int resource_path(const char *uri, char *out, size_t out_n, char *err, size_t err_n)
{
    char shown[300];
    printable(shown, sizeof shown, uri);
    if (uri == NULL) {
        snprintf(err, err_n, "fmuResourceLocation is NULL (expected a file: URI of the FMU's "
                 "resources folder)");
        return 0;
    }
    if (uri[0] == '\0') {
        snprintf(err, err_n, "fmuResourceLocation is empty (expected a file: URI of the FMU's "
                 "resources folder)");
        return 0;
    }
    if (strlen(uri) >= PATH_MAX * 3) {
        snprintf(err, err_n, "fmuResourceLocation is %zu characters long (too long for a path)",
                 strlen(uri));
        return 0;
    }
    const char *colon = strchr(uri, ':');
    const char *first_bad = strpbrk(uri, "/?#");
    if (colon == NULL || (first_bad != NULL && first_bad < colon)) {
        snprintf(err, err_n, "fmuResourceLocation '%s' is not a URI (FMI 2.0 requires a file: URI, "
                 "e.g. file:///path/to/resources)", shown);
        return 0;
    }
    if (!((colon - uri) == 4 && strncasecmp(uri, "file", 4) == 0)) {
        snprintf(err, err_n, "fmuResourceLocation '%s': scheme '%.*s' is not supported (only "
                 "file: URIs of a local folder)", shown, (int)(colon - uri < 40 ? colon - uri : 40), uri);
        return 0;
    }
    const char *p = colon + 1;
    if (p[0] == '/' && p[1] == '/') { /* authority: empty or localhost */
        const char *a = p + 2, *end = strchr(a, '/');
        size_t alen = end ? (size_t)(end - a) : strlen(a);
        if (!(alen == 0 || (alen == 9 && strncasecmp(a, "localhost", 9) == 0))) {
            snprintf(err, err_n, "fmuResourceLocation '%s': host '%.*s' is not supported (only "
                     "local files: file:///path or file://localhost/path)", shown,
                     (int)(alen < 80 ? alen : 80), a);
            return 0;
        }
        if (end == NULL) {
            snprintf(err, err_n, "fmuResourceLocation '%s' has no path", shown);
            return 0;
        }
        p = end;
    }
    if (p[0] != '/') {
        snprintf(err, err_n, "fmuResourceLocation '%s': the path is not absolute", shown);
        return 0;
    }
    if (strpbrk(p, "?#") != NULL) {
        snprintf(err, err_n, "fmuResourceLocation '%s' has a query or fragment ('?' or '#'; "
                 "percent-encode them in a path as %%3F, %%23)", shown);
        return 0;
    }
    char decoded[PATH_MAX * 3];
    size_t k = 0;
    for (const char *q = p; *q; q++) {
        if (*q == '%') {
            int h1 = hexval(q[1]), h2 = h1 < 0 ? -1 : hexval(q[2]);
            if (h1 < 0 || h2 < 0) {
                snprintf(err, err_n, "fmuResourceLocation '%s': '%%' not followed by two hex "
                         "digits (RFC 3986 percent-encoding)", shown);
                return 0;
            }
            int byte = 16 * h1 + h2;
            if (byte == 0) {
                snprintf(err, err_n, "fmuResourceLocation '%s': %%00 (a NUL byte) in the path", shown);
                return 0;
            }
            decoded[k++] = (char)byte;
            q += 2;
        } else {
            decoded[k++] = *q;
        }
    }
    decoded[k] = '\0';
    if (!valid_utf8(decoded)) {
        snprintf(err, err_n, "fmuResourceLocation '%s': the decoded path is not valid UTF-8", shown);
        return 0;
    }
    char real[PATH_MAX];
    if (realpath(decoded, real) == NULL) {
        char dshown[300];
        printable(dshown, sizeof dshown, decoded);
        snprintf(err, err_n, "fmuResourceLocation '%s': folder %s: %s", shown, dshown, strerror(errno));
        return 0;
    }
    struct stat st;
    if (stat(real, &st) != 0 || !S_ISDIR(st.st_mode)) {
        snprintf(err, err_n, "fmuResourceLocation '%s': %s is not a folder", shown, real);
        return 0;
    }
    /* pythonfmu 0.7.0 (fmi2Instantiate) replaces every "%20" in the location by a space and
     * strips "file://": a resolved path has no "//", but a folder name may contain "%20". */
    if (strstr(real, "%20") != NULL || !valid_utf8(real)) {
        snprintf(err, err_n, "fmuResourceLocation '%s': the resources path %s contains '%%20' "
                 "or is not UTF-8, which pythonfmu 0.7.0 cannot pass on; extract the FMU elsewhere",
                 shown, real);
        return 0;
    }
    if (strlen(real) + 1 > out_n) {
        snprintf(err, err_n, "fmuResourceLocation '%s': path too long", shown);
        return 0;
    }
    snprintf(out, out_n, "%s", real);
    return 1;
}

/* The resources folder must be that of the extraction this binary was loaded from (the slave
 * finds the shim through it) and hold pythonfmu's slavemodule.txt and the slave script. */
static int check_resources_folder(const char *res, char *err, size_t err_n)
{
    char path[PATH_MAX + 128];
    snprintf(path, sizeof path, "%s/../binaries/linux64/%s.so", res, HN_MODEL_ID);
    struct stat st;
    if (self_stat_ok && (stat(path, &st) != 0 || st.st_dev != self_stat.st_dev ||
                         st.st_ino != self_stat.st_ino)) {
        snprintf(err, err_n, "fmuResourceLocation: %s is not the resources folder of the "
                 "extracted FMU whose binary the host loaded (%s)", res, self_path);
        return 0;
    }
    snprintf(path, sizeof path, "%s/slavemodule.txt", res);
    FILE *f = fopen(path, "r");
    char module[256] = "";
    if (f == NULL || fgets(module, sizeof module, f) == NULL) {
        if (f) fclose(f);
        snprintf(err, err_n, "fmuResourceLocation: %s has no readable slavemodule.txt: not the "
                 "resources folder of " FMU_NAME, res);
        return 0;
    }
    fclose(f);
    module[strcspn(module, "\r\n \t")] = '\0';
    snprintf(path, sizeof path, "%s/%s.py", res, module);
    if (module[0] == '\0' || stat(path, &st) != 0 || !S_ISREG(st.st_mode)) {
        snprintf(err, err_n, "fmuResourceLocation: %s lacks the slave script %s.py named in "
                 "slavemodule.txt", res, module);
        return 0;
    }
    return 1;
}

static void comp_free(Comp *c)
{
    free_fast(c);
    free_categories(c);
    free(c->instance_name);
    free(c->resources);
    free(c);
}

/* ---- exported FMI 2.0 API ------------------------------------------------------------------ */
EXPORT const char *fmi2GetTypesPlatform(void) { return "default"; }
EXPORT const char *fmi2GetVersion(void) { return "2.0"; }

EXPORT fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                                     fmi2String fmuResourceLocation,
                                     const fmi2CallbackFunctions *functions, fmi2Boolean visible,
                                     fmi2Boolean loggingOn)
{
    if (functions == NULL) return NULL; /* nowhere to say why */
    Comp *c = calloc(1, sizeof *c);
    if (c == NULL) return NULL;
    c->host = *functions;
    c->wrapped = *functions;
    c->wrapped.logger = shim_logger;
    c->wrapped.componentEnvironment = c;
    c->logging_on = loggingOn ? 1 : 0;
    c->state = S_INSTANTIATED;
    char err[2048] = "";

    if (instanceName == NULL || instanceName[0] == '\0') {
        c->instance_name = strdup("?");
        snprintf(err, sizeof err, "fmi2Instantiate: instanceName is %s (it must be a non-empty "
                 "string)", instanceName == NULL ? "NULL" : "empty");
    } else if (!valid_utf8(instanceName)) {
        char shown[300];
        printable(shown, sizeof shown, instanceName);
        c->instance_name = strdup(shown);
        snprintf(err, sizeof err, "fmi2Instantiate: instanceName '%s' is not valid UTF-8", shown);
    } else {
        c->instance_name = strdup(instanceName);
    }
    if (c->instance_name == NULL) { comp_free(c); return NULL; }

    if (!err[0] && fmuType != fmi2CoSimulation)
        snprintf(err, sizeof err, "fmi2Instantiate: " FMU_NAME " supports Co-Simulation only "
                 "(fmuType must be fmi2CoSimulation = 1, got %d)", (int)fmuType);
    if (!err[0] && (fmuGUID == NULL || (HN_GUID[0] != '\0' && strcmp(fmuGUID, HN_GUID) != 0))) {
        char shown[300];
        printable(shown, sizeof shown, fmuGUID);
        snprintf(err, sizeof err, "fmi2Instantiate: fmuGUID '%s' is not this FMU's guid '%s' "
                 "(the model description and the binary do not match)", shown, HN_GUID);
    }
    char res[PATH_MAX], why[1800];
    if (!err[0] && !resource_path(fmuResourceLocation, res, sizeof res, why, sizeof why))
        snprintf(err, sizeof err, "fmi2Instantiate: %s", why);
    if (err[0]) {
        host_log(c, fmi2Error, "logStatusError", err);
        comp_free(c);
        return NULL;
    }

    pthread_once(&load_once, load_inner);
    if (load_error[0]) {
        host_log(c, fmi2Fatal, "logStatusFatal", load_error);
        comp_free(c);
        return NULL;
    }
    if (!check_resources_folder(res, why, sizeof why)) {
        snprintf(err, sizeof err, "fmi2Instantiate: %s", why);
        host_log(c, fmi2Error, "logStatusError", err);
        comp_free(c);
        return NULL;
    }
    c->resources = strdup(res);
    if (c->resources == NULL) { comp_free(c); return NULL; }

    reported_status = fmi2OK;
    reported_fault = 0;
    current_comp = c;
    c->inner = inner.Instantiate(c->instance_name, fmuType, fmuGUID, c->resources, &c->wrapped,
                                 visible, fmi2True);
    int worst = reported_status;
    reported_status = fmi2OK;
    reported_fault = 0;
    current_comp = NULL;
    if (c->inner == NULL || worst >= fmi2Error) {
        if (c->inner == NULL) {
            host_log(c, fmi2Fatal, "logStatusFatal",
                     "fmi2Instantiate: the Python slave of " FMU_NAME " could not be created "
                     "(see the messages above)");
        } else {
            inner.FreeInstance(c->inner);
        }
        comp_free(c);
        return NULL;
    }
    comp_register(c);
    return c;
}

EXPORT void fmi2FreeInstance(fmi2Component comp)
{
    Comp *c = (Comp *)comp;
    if (c == NULL || !comp_is_live(c)) return;
    comp_unregister(c);
    State *mine = states_of(c);
    current_comp = c;
    /* After a fatal error pythonfmu has already released its Python objects: freeing again
     * would release them twice, so the (small) inner instance and its states are leaked. */
    while (mine != NULL) {
        State *next = mine->next;
        if (c->state != S_FATAL && c->inner != NULL) inner.FreeFMUstate(c->inner, &mine->inner);
        free(mine);
        mine = next;
    }
    if (c->state != S_FATAL && c->inner != NULL) inner.FreeInstance(c->inner);
    current_comp = NULL;
    reported_status = fmi2OK;
    reported_fault = 0;
    reported_message[0] = '\0';
    comp_free(c);
}

EXPORT fmi2Status fmi2SetDebugLogging(fmi2Component comp, fmi2Boolean loggingOn,
                                      size_t nCategories, const fmi2String categories[])
{
    BEGIN(comp, C_SetDebugLogging);
    if (nCategories > 0 && categories == NULL)
        return reject(c, "fmi2SetDebugLogging: categories is NULL with nCategories = %zu", nCategories);
    if (nCategories > MAX_CATEGORIES)
        return reject(c, "fmi2SetDebugLogging: nCategories = %zu exceeds %d", nCategories, MAX_CATEGORIES);
    for (size_t i = 0; i < nCategories; i++)
        if (categories[i] == NULL || !valid_utf8(categories[i]))
            return reject(c, "fmi2SetDebugLogging: category %zu is %s", i,
                          categories[i] == NULL ? "NULL" : "not valid UTF-8");
    char **copy = NULL;
    if (nCategories > 0) {
        copy = calloc(nCategories, sizeof(char *));
        if (copy == NULL) return reject(c, "fmi2SetDebugLogging: out of memory");
        for (size_t i = 0; i < nCategories; i++) {
            copy[i] = strdup(categories[i]);
            if (copy[i] == NULL) {
                for (size_t j = 0; j < i; j++) free(copy[j]);
                free(copy);
                return reject(c, "fmi2SetDebugLogging: out of memory");
            }
        }
    }
    free_categories(c);
    c->categories = copy;
    c->n_categories = nCategories;
    c->logging_on = loggingOn ? 1 : 0;
    current_comp = NULL;
    return fmi2OK;
}

EXPORT fmi2Status fmi2SetupExperiment(fmi2Component comp, fmi2Boolean toleranceDefined,
                                      fmi2Real tolerance, fmi2Real startTime,
                                      fmi2Boolean stopTimeDefined, fmi2Real stopTime)
{
    BEGIN(comp, C_SetupExperiment);
    fmi2Status s = finish(c, C_SetupExperiment,
                          inner.SetupExperiment(c->inner, toleranceDefined, tolerance, startTime,
                                                stopTimeDefined, stopTime));
    if (s <= fmi2Warning) c->start_time = c->last_time = startTime;
    return s;
}

EXPORT fmi2Status fmi2EnterInitializationMode(fmi2Component comp)
{
    BEGIN(comp, C_EnterInitializationMode);
    fmi2Status s = finish(c, C_EnterInitializationMode, inner.EnterInitializationMode(c->inner));
    if (s <= fmi2Warning) c->state = S_INIT;
    return s;
}

EXPORT fmi2Status fmi2ExitInitializationMode(fmi2Component comp)
{
    BEGIN(comp, C_ExitInitializationMode);
    fmi2Status s = finish(c, C_ExitInitializationMode, inner.ExitInitializationMode(c->inner));
    if (s >= fmi2Error) {
        /* a failed initialization is sticky: the model cannot be used */
        enter_error_state(c, "fmi2ExitInitializationMode");
    } else {
        c->state = S_STEP_COMPLETE;
        c->last_time = c->start_time;
        c->wants_terminate = 0;
    }
    return s;
}

EXPORT fmi2Status fmi2Terminate(fmi2Component comp)
{
    BEGIN(comp, C_Terminate);
    fmi2Status s = finish(c, C_Terminate, inner.Terminate(c->inner));
    if (s <= fmi2Warning) c->state = S_TERMINATED;
    return s;
}

EXPORT fmi2Status fmi2Reset(fmi2Component comp)
{
    BEGIN(comp, C_Reset);
    fmi2Status s = finish(c, C_Reset, inner.Reset(c->inner));
    if (s <= fmi2Warning) {
        c->state = S_INSTANTIATED;
        c->start_time = c->last_time = 0.0;
        c->wants_terminate = 0;
        c->error_reason[0] = '\0';
    }
    return s;
}

#define CHECK_ARRAYS(fn, vr, nvr, value)                                                     \
    if (nvr == 0) { current_comp = NULL; return fmi2OK; }                                     \
    if (vr == NULL || value == NULL)                                                          \
        return reject(c, fn ": %s is NULL with nvr = %zu", vr == NULL ? "vr" : "value", nvr); \
    if (nvr > MAX_NVR) return reject(c, fn ": nvr = %zu exceeds %u", nvr, MAX_NVR);

#define GETSET(fn, T)                                                                     \
    EXPORT fmi2Status fmi2##fn(fmi2Component comp, const fmi2ValueReference vr[],        \
                               size_t nvr, T value[])                                     \
    {                                                                                     \
        BEGIN(comp, C_##fn);                                                              \
        CHECK_ARRAYS("fmi2" #fn, vr, nvr, value)                                          \
        return finish(c, C_##fn, inner.fn(c->inner, vr, nvr, value));                    \
    }
GETSET(GetInteger, fmi2Integer)
GETSET(GetBoolean, fmi2Boolean)
GETSET(SetInteger, const fmi2Integer)
GETSET(SetBoolean, const fmi2Boolean)
#undef GETSET

EXPORT fmi2Status fmi2GetString(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr,
                                fmi2String value[])
{
    BEGIN(comp, C_GetString);
    CHECK_ARRAYS("fmi2GetString", vr, nvr, value)
    return finish(c, C_GetString, inner.GetString(c->inner, vr, nvr, value));
}

/* pythonfmu 0.7.0 turns a string that is not UTF-8 into a NULL Python object (a fatal error or
 * a crash) and a NULL string into None: both are refused here, naming the variable. */
EXPORT fmi2Status fmi2SetString(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr,
                                const fmi2String value[])
{
    BEGIN(comp, C_SetString);
    CHECK_ARRAYS("fmi2SetString", vr, nvr, value)
    for (size_t i = 0; i < nvr; i++) {
        if (value[i] == NULL || !valid_utf8(value[i])) {
            char what[400];
            describe_vr(c, vr[i], what, sizeof what);
            return reject(c, "fmi2SetString: the value for %s is %s; value rejected", what,
                          value[i] == NULL ? "NULL" : "not valid UTF-8");
        }
    }
    return finish(c, C_SetString, inner.SetString(c->inner, vr, nvr, value));
}

/* Every output fmi2GetReal reports with fmi2OK (or fmi2Warning) is finite: a NaN or an
 * infinity (extreme but finite inputs or parameters, a state restored from forged bytes) is
 * fmi2Error naming the first such output and the time; the instance keeps its state (the host
 * may change the inputs or restore an FMU state). Inputs and parameters are returned as set. */
static fmi2Status finite_outputs(Comp *c, const fmi2ValueReference vr[], size_t nvr,
                                 const fmi2Real value[], fmi2Status s)
{
    size_t bad = nvr, n_bad = 0;
    for (size_t i = 0; i < nvr; i++) {
        double v = value[i];
        if (!(v - v == 0.0) && maybe_output(c, vr[i])) {
            if (bad == nvr) bad = i;
            n_bad++;
        }
    }
    if (n_bad == 0) return s;
    char what[400], more[64] = "";
    describe_vr(c, vr[bad], what, sizeof what);
    if (n_bad > 1) snprintf(more, sizeof more, " (and %zu more)", n_bad - 1);
    return reject(c, "fmi2GetReal: output %s%s is %s at t=%.17g s: not finite (inputs or "
                  "parameters outside the model's range); the outputs are undefined",
                  what, more, isnan(value[bad]) ? "NaN" : value[bad] > 0 ? "inf" : "-inf",
                  c->state == S_INIT || c->state == S_INSTANTIATED ? c->start_time : c->last_time);
}

EXPORT fmi2Status fmi2GetReal(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr,
                              fmi2Real value[])
{
    BEGIN(comp, C_GetReal);
    CHECK_ARRAYS("fmi2GetReal", vr, nvr, value)
    Fast *f = c->fast;
    if (f != NULL && f->out_valid) {
        const unsigned lo = (unsigned)f->out_vr0, n = (unsigned)f->n_out;
        size_t i = 0;
        for (; i < nvr; i++) {
            unsigned k = vr[i] - lo; /* wraps for vr < lo */
            if (k >= n) break;
            double v = f->out[k];
            if (!(v - v == 0.0)) break; /* NaN or inf: the slow path reports it */
            value[i] = v;
        }
        if (i == nvr) { current_comp = NULL; return fmi2OK; }
    }
    fmi2Status s = finish(c, C_GetReal, inner.GetReal(c->inner, vr, nvr, value));
    return s <= fmi2Warning ? finite_outputs(c, vr, nvr, value, s) : s;
}

EXPORT fmi2Status fmi2SetReal(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr,
                              const fmi2Real value[])
{
    BEGIN(comp, C_SetReal);
    CHECK_ARRAYS("fmi2SetReal", vr, nvr, value)
    Fast *f = c->fast;
    if (f != NULL && f->in_fast) {
        size_t i = 0;
        for (; i < nvr; i++) {
            double v = value[i];
            if (vr[i] >= (unsigned)f->n_in || !(v - v == 0.0)) break; /* not an input, or NaN/inf */
        }
        if (i == nvr) {
            for (i = 0; i < nvr; i++) f->in[vr[i]] = value[i];
            current_comp = NULL;
            return fmi2OK;
        }
    }
    return finish(c, C_SetReal, inner.SetReal(c->inner, vr, nvr, value));
}

/* ---- FMU state -------------------------------------------------------------------------------
 * The host gets a State* (registered); pythonfmu's own state (a PyObject*) stays inside. */
static State *live_state_arg(Comp *c, Call call, const void *s, fmi2Status *status)
{
    int foreign = 0;
    State *st = state_lookup(c, s, &foreign);
    if (st == NULL)
        *status = reject(c, "%s: FMU state %p is %s", STATE_TABLE[call].name, s,
                         foreign ? "another instance's (an FMU state belongs to the instance "
                                   "that made it)"
                                 : "not a live FMU state of this instance (already freed with "
                                   "fmi2FreeFMUstate, never returned by fmi2GetFMUstate or "
                                   "fmi2DeSerializeFMUstate, or from another FMU)");
    return st;
}

EXPORT fmi2Status fmi2GetFMUstate(fmi2Component comp, fmi2FMUstate *state)
{
    BEGIN(comp, C_GetFMUstate);
    if (state == NULL) return reject(c, "fmi2GetFMUstate: FMUstate is NULL");
    State *reuse = NULL;
    fmi2Status s = fmi2OK;
    if (*state != NULL) { /* FMI 2.0: a previous state of this instance, to be overwritten */
        reuse = live_state_arg(c, C_GetFMUstate, *state, &s);
        if (reuse == NULL) return s;
    }
    fmi2FMUstate in = NULL;
    s = finish(c, C_GetFMUstate, inner.GetFMUstate(c->inner, &in));
    if (s >= fmi2Error) {
        if (in != NULL && c->state != S_FATAL) inner.FreeFMUstate(c->inner, &in);
        return s;
    }
    if (reuse != NULL) {
        inner.FreeFMUstate(c->inner, &reuse->inner);
        reuse->inner = in;
        reuse->state = c->state;
        reuse->start_time = c->start_time;
        reuse->last_time = c->last_time;
        reuse->wants_terminate = c->wants_terminate;
        reuse->inner_size = 0;
        return s;
    }
    State *st = state_new(c, in);
    if (st == NULL) {
        inner.FreeFMUstate(c->inner, &in);
        return reject(c, "fmi2GetFMUstate: out of memory");
    }
    *state = st;
    return s;
}

EXPORT fmi2Status fmi2SetFMUstate(fmi2Component comp, fmi2FMUstate state)
{
    BEGIN(comp, C_SetFMUstate);
    if (state == NULL) return reject(c, "fmi2SetFMUstate: FMUstate is NULL");
    fmi2Status s = fmi2OK;
    State *st = live_state_arg(c, C_SetFMUstate, state, &s);
    if (st == NULL) return s;
    current_comp = c;
    s = finish(c, C_SetFMUstate, inner.SetFMUstate(c->inner, st->inner));
    if (s <= fmi2Warning) {
        c->state = st->state;
        c->start_time = st->start_time;
        c->last_time = st->last_time;
        c->wants_terminate = st->wants_terminate;
        if (c->state == S_ERROR) {
            snprintf(c->error_reason, sizeof c->error_reason, "with fmi2SetFMUstate (the state "
                     "was taken in the error state)");
            if (c->fast != NULL) c->fast->in_fast = c->fast->out_valid = 0;
        }
    }
    return s;
}

EXPORT fmi2Status fmi2FreeFMUstate(fmi2Component comp, fmi2FMUstate *state)
{
    BEGIN(comp, C_FreeFMUstate);
    if (state == NULL || *state == NULL) { current_comp = NULL; return fmi2OK; }
    fmi2Status s = fmi2OK;
    State *st = live_state_arg(c, C_FreeFMUstate, *state, &s);
    if (st == NULL) return s;
    state_unregister(st);
    current_comp = c;
    s = finish(c, C_FreeFMUstate, inner.FreeFMUstate(c->inner, &st->inner));
    free(st);
    *state = NULL;
    return s;
}

/* Serialized form: a header, then pythonfmu's bytes.
 *   0  8 bytes  magic "FMUSTv02"
 *   8  1 byte   state-machine state (bit index)
 *   9  1 byte   wants_terminate
 *  10  2 bytes  length g of the guid (little endian)
 *  12  8 bytes  startTime (IEEE double, little endian)
 *  20  8 bytes  lastSuccessfulTime
 *  28  g bytes  guid (HN_GUID, or HN_MODEL_ID when built without one)
 *  28+g ...     pythonfmu's serialization of the slave's state */
#define SER_MAGIC "FMUSTv02"
#define SER_FIXED 28
static const char *ser_id(void) { return HN_GUID[0] ? HN_GUID : HN_MODEL_ID; }

static int bit_index(int s)
{
    for (int i = 0; i < N_STATES; i++)
        if (s == (1 << i)) return i;
    return 0;
}

static void put_double(fmi2Byte *p, double v)
{
    uint64_t u;
    memcpy(&u, &v, 8);
    for (int i = 0; i < 8; i++) p[i] = (fmi2Byte)((u >> (8 * i)) & 0xFF);
}

static double get_double(const fmi2Byte *p)
{
    uint64_t u = 0;
    for (int i = 0; i < 8; i++) u |= (uint64_t)(unsigned char)p[i] << (8 * i);
    double v;
    memcpy(&v, &u, 8);
    return v;
}

static fmi2Status inner_size(Comp *c, State *st, Call call, size_t *n)
{
    if (st->inner_size == 0) {
        size_t sz = 0;
        current_comp = c;
        fmi2Status s = finish(c, call, inner.SerializedFMUstateSize(c->inner, st->inner, &sz));
        if (s >= fmi2Error) return s;
        st->inner_size = sz;
    }
    *n = st->inner_size;
    return fmi2OK;
}

EXPORT fmi2Status fmi2SerializedFMUstateSize(fmi2Component comp, fmi2FMUstate state, size_t *size)
{
    BEGIN(comp, C_SerializedFMUstateSize);
    if (state == NULL || size == NULL)
        return reject(c, "fmi2SerializedFMUstateSize: %s is NULL", state == NULL ? "FMUstate" : "size");
    fmi2Status s = fmi2OK;
    State *st = live_state_arg(c, C_SerializedFMUstateSize, state, &s);
    if (st == NULL) return s;
    size_t n = 0;
    s = inner_size(c, st, C_SerializedFMUstateSize, &n);
    if (s >= fmi2Error) return s;
    *size = SER_FIXED + strlen(ser_id()) + n;
    current_comp = NULL;
    return s;
}

EXPORT fmi2Status fmi2SerializeFMUstate(fmi2Component comp, fmi2FMUstate state,
                                        fmi2Byte serializedState[], size_t size)
{
    BEGIN(comp, C_SerializeFMUstate);
    if (state == NULL || serializedState == NULL)
        return reject(c, "fmi2SerializeFMUstate: %s is NULL",
                      state == NULL ? "FMUstate" : "serializedState");
    fmi2Status s = fmi2OK;
    State *st = live_state_arg(c, C_SerializeFMUstate, state, &s);
    if (st == NULL) return s;
    size_t n = 0;
    s = inner_size(c, st, C_SerializeFMUstate, &n);
    if (s >= fmi2Error) return s;
    size_t g = strlen(ser_id()), need = SER_FIXED + g + n;
    if (size < need)
        return reject(c, "fmi2SerializeFMUstate: size %zu is smaller than "
                      "fmi2SerializedFMUstateSize (%zu)", size, need);
    memcpy(serializedState, SER_MAGIC, 8);
    serializedState[8] = (fmi2Byte)bit_index(st->state);
    serializedState[9] = (fmi2Byte)(st->wants_terminate ? 1 : 0);
    serializedState[10] = (fmi2Byte)(g & 0xFF);
    serializedState[11] = (fmi2Byte)((g >> 8) & 0xFF);
    put_double(serializedState + 12, st->start_time);
    put_double(serializedState + 20, st->last_time);
    memcpy(serializedState + SER_FIXED, ser_id(), g);
    current_comp = c;
    /* pythonfmu copies exactly the size it is given from its bytes: give it n */
    return finish(c, C_SerializeFMUstate,
                  inner.SerializeFMUstate(c->inner, st->inner, serializedState + SER_FIXED + g, n));
}

EXPORT fmi2Status fmi2DeSerializeFMUstate(fmi2Component comp, const fmi2Byte serializedState[],
                                          size_t size, fmi2FMUstate *state)
{
    BEGIN(comp, C_DeSerializeFMUstate);
    if (serializedState == NULL || state == NULL)
        return reject(c, "fmi2DeSerializeFMUstate: %s is NULL",
                      state == NULL ? "FMUstate" : "serializedState");
    State *reuse = NULL;
    fmi2Status s = fmi2OK;
    if (*state != NULL) {
        reuse = live_state_arg(c, C_DeSerializeFMUstate, *state, &s);
        if (reuse == NULL) return s;
    }
    size_t g = strlen(ser_id());
    if (size < SER_FIXED || memcmp(serializedState, SER_MAGIC, 8) != 0)
        return reject(c, "fmi2DeSerializeFMUstate: not a serialized " HN_MODEL_ID " FMU state (%zu "
                      "bytes without its header)", size);
    size_t g_in = (size_t)(unsigned char)serializedState[10] |
                  ((size_t)(unsigned char)serializedState[11] << 8);
    if (g_in != g || size < SER_FIXED + g || memcmp(serializedState + SER_FIXED, ser_id(), g) != 0)
        return reject(c, "fmi2DeSerializeFMUstate: the state was serialized by another FMU or "
                      "another build of " FMU_NAME " (guid differs from %s)", ser_id());
    int idx = (unsigned char)serializedState[8];
    int st_bit = idx < N_STATES ? 1 << idx : 0;
    double t0 = get_double(serializedState + 12), tl = get_double(serializedState + 20);
    if (!(st_bit & S_LIVE) || (unsigned char)serializedState[9] > 1 || !isfinite(t0) || !isfinite(tl))
        return reject(c, "fmi2DeSerializeFMUstate: corrupt serialized state header");
    fmi2FMUstate in = NULL;
    current_comp = c;
    s = finish(c, C_DeSerializeFMUstate,
               inner.DeSerializeFMUstate(c->inner, serializedState + SER_FIXED + g,
                                         size - SER_FIXED - g, &in));
    if (s >= fmi2Error) {
        if (in != NULL && c->state != S_FATAL) inner.FreeFMUstate(c->inner, &in);
        return s;
    }
    State *st = reuse;
    if (st != NULL) {
        inner.FreeFMUstate(c->inner, &st->inner);
        st->inner = in;
        st->inner_size = 0;
    } else {
        st = state_new(c, in);
        if (st == NULL) {
            inner.FreeFMUstate(c->inner, &in);
            return reject(c, "fmi2DeSerializeFMUstate: out of memory");
        }
    }
    st->state = st_bit;
    st->wants_terminate = serializedState[9];
    st->start_time = t0;
    st->last_time = tl;
    *state = st;
    return s;
}

/* ---- unsupported calls -------------------------------------------------------------------- */
EXPORT fmi2Status fmi2GetDirectionalDerivative(fmi2Component comp, const fmi2ValueReference u[],
                                               size_t nu, const fmi2ValueReference z[], size_t nz,
                                               const fmi2Real du[], fmi2Real dz[])
{
    (void)u; (void)nu; (void)z; (void)nz; (void)du; (void)dz;
    BEGIN(comp, C_GetDirectionalDerivative);
    return reject(c, "fmi2GetDirectionalDerivative is not supported (providesDirectionalDerivative=false)");
}

EXPORT fmi2Status fmi2SetRealInputDerivatives(fmi2Component comp, const fmi2ValueReference vr[],
                                              size_t nvr, const fmi2Integer order[],
                                              const fmi2Real value[])
{
    (void)vr; (void)nvr; (void)order; (void)value;
    BEGIN(comp, C_SetRealInputDerivatives);
    return reject(c, "fmi2SetRealInputDerivatives is not supported (canInterpolateInputs=false)");
}

EXPORT fmi2Status fmi2GetRealOutputDerivatives(fmi2Component comp, const fmi2ValueReference vr[],
                                               size_t nvr, const fmi2Integer order[],
                                               fmi2Real value[])
{
    (void)vr; (void)nvr; (void)order; (void)value;
    BEGIN(comp, C_GetRealOutputDerivatives);
    return reject(c, "fmi2GetRealOutputDerivatives is not supported (maxOutputDerivativeOrder=0)");
}

EXPORT fmi2Status fmi2CancelStep(fmi2Component comp)
{
    BEGIN(comp, C_CancelStep);
    return reject(c, "fmi2CancelStep is not supported (fmi2DoStep never returns fmi2Pending)");
}

/* ---- stepping and status ---------------------------------------------------------------------- */
EXPORT fmi2Status fmi2DoStep(fmi2Component comp, fmi2Real currentCommunicationPoint,
                             fmi2Real communicationStepSize,
                             fmi2Boolean noSetFMUStatePriorToCurrentPoint)
{
    BEGIN(comp, C_DoStep);
    fmi2Status s = finish(c, C_DoStep,
                          inner.DoStep(c->inner, currentCommunicationPoint, communicationStepSize,
                                       noSetFMUStatePriorToCurrentPoint));
    if (c->state == S_ERROR || c->state == S_FATAL) return s;
    if (s <= fmi2Warning) { /* pythonfmu's own bookkeeping is t + h, so is this */
        c->state = S_STEP_COMPLETE;
        c->last_time = currentCommunicationPoint + communicationStepSize;
        c->wants_terminate = 0;
    } else if (s == fmi2Discard) { /* the slave restored the state of the step's start */
        c->state = S_STEP_FAILED;
        c->last_time = currentCommunicationPoint;
        c->wants_terminate = 1;
    } /* fmi2Error without a fault: the step was refused, nothing changed */
    return s;
}

EXPORT fmi2Status fmi2GetStatus(fmi2Component comp, const fmi2StatusKind s, fmi2Status *value)
{
    BEGIN(comp, C_GetStatus);
    if (value == NULL) return reject(c, "fmi2GetStatus: value is NULL");
    current_comp = NULL;
    if (s == fmi2DoStepStatus) { /* doStep is synchronous: it never is pending */
        *value = fmi2OK;
        return fmi2OK;
    }
    return fmi2Discard;
}

EXPORT fmi2Status fmi2GetRealStatus(fmi2Component comp, const fmi2StatusKind s, fmi2Real *value)
{
    BEGIN(comp, C_GetRealStatus);
    if (value == NULL) return reject(c, "fmi2GetRealStatus: value is NULL");
    current_comp = NULL;
    if (s != fmi2LastSuccessfulTime) return fmi2Discard;
    *value = c->last_time;
    return fmi2OK;
}

EXPORT fmi2Status fmi2GetIntegerStatus(fmi2Component comp, const fmi2StatusKind s,
                                       fmi2Integer *value)
{
    (void)s; (void)value;
    BEGIN(comp, C_GetIntegerStatus);
    current_comp = NULL;
    return fmi2Discard;
}

EXPORT fmi2Status fmi2GetBooleanStatus(fmi2Component comp, const fmi2StatusKind s,
                                       fmi2Boolean *value)
{
    BEGIN(comp, C_GetBooleanStatus);
    if (value == NULL) return reject(c, "fmi2GetBooleanStatus: value is NULL");
    current_comp = NULL;
    if (s != fmi2Terminated) return fmi2Discard;
    *value = c->wants_terminate ? fmi2True : fmi2False;
    return fmi2OK;
}

EXPORT fmi2Status fmi2GetStringStatus(fmi2Component comp, const fmi2StatusKind s, fmi2String *value)
{
    (void)s; (void)value;
    BEGIN(comp, C_GetStringStatus);
    current_comp = NULL;
    return fmi2Discard;
}
