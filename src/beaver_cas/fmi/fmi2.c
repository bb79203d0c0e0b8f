/* beaver_cas FMI 2.0 wrapper (Model Exchange and Co-Simulation) around bc_core.h (part of beaver_cas, MIT licence). */
#include "fmi2Functions.h"
#include "bc_core.h"

typedef struct {
    bc_core *core;
    fmi2CallbackFunctions callbacks;
    char name[128];
} bc2_instance;

static void bc2_log(void *owner, int error, const char *message) {
    bc2_instance *inst = (bc2_instance *)owner;
    if (inst->callbacks.logger != NULL)
        inst->callbacks.logger(inst->callbacks.componentEnvironment, inst->name, error ? fmi2Error : fmi2OK,
                               error ? "logStatusError" : "logAll", "%s", message);
}

#define CORE(c) (((bc2_instance *)(c))->core)
#define STATUS(failed) ((failed) ? fmi2Error : fmi2OK)

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t n, const fmi2String categories[]) {
    (void)n;
    (void)categories;
    CORE(c)->debug = loggingOn ? 1 : 0;
    return fmi2OK;
}

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation, const fmi2CallbackFunctions *functions,
                              fmi2Boolean visible, fmi2Boolean loggingOn) {
    bc2_instance *inst;
    (void)fmuResourceLocation;
    (void)visible;
    if (functions == NULL) return NULL;
    if (fmuGUID == NULL || strcmp(fmuGUID, BC_TOKEN) != 0) {
        if (functions->logger != NULL)
            functions->logger(functions->componentEnvironment, instanceName, fmi2Error, "logStatusError",
                              "the GUID %s is not this FMU's %s", fmuGUID ? fmuGUID : "(null)", BC_TOKEN);
        return NULL;
    }
    if ((fmuType == fmi2CoSimulation && !BC_HAS_CS) || (fmuType == fmi2ModelExchange && !BC_HAS_ME)) {
        if (functions->logger != NULL)
            functions->logger(functions->componentEnvironment, instanceName, fmi2Error, "logStatusError",
                              "this FMU was exported without %s", fmuType == fmi2CoSimulation ? "Co-Simulation" : "Model Exchange");
        return NULL;
    }
    inst = (bc2_instance *)calloc(1, sizeof(bc2_instance));
    if (inst == NULL) return NULL;
    inst->callbacks = *functions;
    snprintf(inst->name, sizeof inst->name, "%s", instanceName ? instanceName : "beaver");
    inst->core = bc_new(fmuType == fmi2CoSimulation, bc2_log, inst, loggingOn ? 1 : 0);
    if (inst->core == NULL) {
        free(inst);
        return NULL;
    }
    return inst;
}

void fmi2FreeInstance(fmi2Component c) {
    if (c == NULL) return;
    free(CORE(c));
    free(c);
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined, fmi2Real tolerance, fmi2Real startTime,
                               fmi2Boolean stopTimeDefined, fmi2Real stopTime) {
    (void)toleranceDefined;
    (void)tolerance;
    (void)stopTimeDefined;
    (void)stopTime;
    CORE(c)->s.t = startTime;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) {
    CORE(c)->s.mode = BC_INITIALIZING;
    return fmi2OK;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c) { return STATUS(bc_exit_initialization(CORE(c))); }

fmi2Status fmi2Terminate(fmi2Component c) {
    CORE(c)->s.mode = BC_TERMINATED;
    return fmi2OK;
}

fmi2Status fmi2Reset(fmi2Component c) {
    bc_reset(CORE(c));
    return fmi2OK;
}

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Real value[]) {
    return STATUS(bc_get(CORE(c), vr, nvr, value));
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Real value[]) {
    return STATUS(bc_set(CORE(c), vr, nvr, value));
}

static fmi2Status bc2_no_variables(fmi2Component c, size_t nvr, const char *what) {
    if (nvr == 0) return fmi2OK;
    bc_logf(CORE(c), 1, "this FMU has no %s variables", what);
    return fmi2Error;
}

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Integer value[]) {
    (void)vr;
    (void)value;
    return bc2_no_variables(c, nvr, "Integer");
}

fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Boolean value[]) {
    (void)vr;
    (void)value;
    return bc2_no_variables(c, nvr, "Boolean");
}

fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2String value[]) {
    (void)vr;
    (void)value;
    return bc2_no_variables(c, nvr, "String");
}

fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Integer value[]) {
    (void)vr;
    (void)value;
    return bc2_no_variables(c, nvr, "Integer");
}

fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Boolean value[]) {
    (void)vr;
    (void)value;
    return bc2_no_variables(c, nvr, "Boolean");
}

fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2String value[]) {
    (void)vr;
    (void)value;
    return bc2_no_variables(c, nvr, "String");
}

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *FMUstate) {
    return STATUS(bc_save_state(CORE(c), FMUstate));
}

fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate FMUstate) {
    return STATUS(bc_restore_state(CORE(c), (const bc_state *)FMUstate));
}

fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *FMUstate) {
    (void)c;
    free(*FMUstate);
    *FMUstate = NULL;
    return fmi2OK;
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate FMUstate, size_t *size) {
    (void)c;
    (void)FMUstate;
    *size = sizeof(bc_state);
    return fmi2OK;
}

fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate FMUstate, fmi2Byte serializedState[], size_t size) {
    if (size < sizeof(bc_state) || FMUstate == NULL) {
        bc_logf(CORE(c), 1, "serialize: a buffer of %lu bytes is needed", (unsigned long)sizeof(bc_state));
        return fmi2Error;
    }
    memcpy(serializedState, FMUstate, sizeof(bc_state));
    return fmi2OK;
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte serializedState[], size_t size,
                                   fmi2FMUstate *FMUstate) {
    bc_state *s = (bc_state *)*FMUstate;
    int failed = bc_deserialize(CORE(c), serializedState, size, &s);
    *FMUstate = s;
    return STATUS(failed);
}

fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference vUnknown_ref[], size_t nUnknown,
                                        const fmi2ValueReference vKnown_ref[], size_t nKnown, const fmi2Real dvKnown[],
                                        fmi2Real dvUnknown[]) {
    return STATUS(bc_directional(CORE(c), vUnknown_ref, nUnknown, vKnown_ref, nKnown, dvKnown, dvUnknown));
}

/* Model Exchange */
fmi2Status fmi2EnterEventMode(fmi2Component c) {
    (void)c;
    return fmi2OK;
}

fmi2Status fmi2NewDiscreteStates(fmi2Component c, fmi2EventInfo *info) {
    (void)c;
    info->newDiscreteStatesNeeded = fmi2False;
    info->terminateSimulation = fmi2False;
    info->nominalsOfContinuousStatesChanged = fmi2False;
    info->valuesOfContinuousStatesChanged = fmi2False;
    info->nextEventTimeDefined = fmi2False;
    info->nextEventTime = 0.0;
    return fmi2OK;
}

fmi2Status fmi2EnterContinuousTimeMode(fmi2Component c) {
    (void)c;
    return fmi2OK;
}

fmi2Status fmi2CompletedIntegratorStep(fmi2Component c, fmi2Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi2Boolean *enterEventMode, fmi2Boolean *terminateSimulation) {
    (void)noSetFMUStatePriorToCurrentPoint;
    *enterEventMode = fmi2False;
    *terminateSimulation = fmi2False;
    return STATUS(bc_check(CORE(c), CORE(c)->s.z, "after an integrator step"));
}

fmi2Status fmi2SetTime(fmi2Component c, fmi2Real time) {
    CORE(c)->s.t = time;
    return fmi2OK;
}

fmi2Status fmi2SetContinuousStates(fmi2Component c, const fmi2Real x[], size_t nx) {
    if (nx != BC_NZ) {
        bc_logf(CORE(c), 1, "set continuous states: %lu given, the FMU has %d", (unsigned long)nx, BC_NZ);
        return fmi2Error;
    }
    memcpy(CORE(c)->s.z, x, sizeof(double) * BC_NZ);
    return fmi2OK;
}

fmi2Status fmi2GetDerivatives(fmi2Component c, fmi2Real derivatives[], size_t nx) {
    if (nx != BC_NZ || bc_derivatives(CORE(c))) return fmi2Error;
    memcpy(derivatives, CORE(c)->zdot, sizeof(double) * BC_NZ);
    return fmi2OK;
}

fmi2Status fmi2GetEventIndicators(fmi2Component c, fmi2Real eventIndicators[], size_t ni) {
    (void)c;
    (void)eventIndicators;
    return ni == 0 ? fmi2OK : fmi2Error;
}

fmi2Status fmi2GetContinuousStates(fmi2Component c, fmi2Real x[], size_t nx) {
    if (nx != BC_NZ) return fmi2Error;
    memcpy(x, CORE(c)->s.z, sizeof(double) * BC_NZ);
    return fmi2OK;
}

fmi2Status fmi2GetNominalsOfContinuousStates(fmi2Component c, fmi2Real x_nominal[], size_t nx) {
    size_t i;
    (void)c;
    if (nx != BC_NZ) return fmi2Error;
    for (i = 0; i < nx; ++i) x_nominal[i] = bc_nominal[i];
    return fmi2OK;
}

/* Co-Simulation */
fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                       const fmi2Integer order[], const fmi2Real value[]) {
    (void)vr;
    (void)order;
    (void)value;
    if (nvr == 0) return fmi2OK;
    bc_logf(CORE(c), 1, "the inputs are held over a communication step; input derivatives are not used");
    return fmi2Error;
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                        const fmi2Integer order[], fmi2Real value[]) {
    (void)vr;
    (void)order;
    (void)value;
    if (nvr == 0) return fmi2OK;
    bc_logf(CORE(c), 1, "output derivatives are not provided");
    return fmi2Error;
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint, fmi2Real communicationStepSize,
                      fmi2Boolean noSetFMUStatePriorToCurrentPoint) {
    (void)noSetFMUStatePriorToCurrentPoint;
    return STATUS(bc_do_step(CORE(c), currentCommunicationPoint, communicationStepSize));
}

fmi2Status fmi2CancelStep(fmi2Component c) {
    (void)c;
    return fmi2Error;
}

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value) {
    (void)c;
    (void)s;
    *value = fmi2OK;
    return fmi2OK;
}

fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value) {
    if (s != fmi2LastSuccessfulTime) return fmi2Discard;
    *value = CORE(c)->s.t;
    return fmi2OK;
}

fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value) {
    (void)c;
    (void)s;
    (void)value;
    return fmi2Discard;
}

fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value) {
    (void)c;
    (void)s;
    (void)value;
    return fmi2Discard;
}

fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value) {
    (void)c;
    (void)s;
    (void)value;
    return fmi2Discard;
}
