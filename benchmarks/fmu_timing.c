/* fmu_timing.c - times an FMU's binary directly, without an importer's overhead.
 *
 *   fmu_timing <unzipped FMU dir> <modelIdentifier> <guid> <states> <evaluations> <steps> <step size>
 *
 * Prints two lines: "derivatives <ns per fmi2SetContinuousStates + fmi2GetDerivatives>" (Model
 * Exchange; the states are perturbed every call so the model is really evaluated) and
 * "dostep <us per fmi2DoStep>" (Co-Simulation from t = 0 with the FMU's default solver). */
#define _POSIX_C_SOURCE 200809L
#include <dlfcn.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>
#include "fmi2Functions.h"

static void logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status,
                   fmi2String category, fmi2String message, ...) {
    (void)env; (void)category;
    va_list args;
    va_start(args, message);
    fprintf(stderr, "%s [%d]: ", name, status);
    vfprintf(stderr, message, args);
    fputc('\n', stderr);
    va_end(args);
}

static double now(void) {
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return t.tv_sec + 1e-9 * t.tv_nsec;
}

#define LOAD(name) fmi2##name##TYPE *name = (fmi2##name##TYPE *)dlsym(lib, "fmi2" #name); \
    if (!name) { fprintf(stderr, "missing fmi2" #name "\n"); return 1; }

int main(int argc, char **argv) {
    if (argc != 8) {
        fprintf(stderr, "usage: %s <dir> <id> <guid> <states> <evaluations> <steps> <h>\n", argv[0]);
        return 2;
    }
    char path[4096], uri[4200];
    snprintf(path, sizeof path, "%s/binaries/linux64/%s.so", argv[1], argv[2]);
    snprintf(uri, sizeof uri, "file://%s/resources", argv[1]);
    size_t n = (size_t)atol(argv[4]);
    long evaluations = atol(argv[5]), steps = atol(argv[6]);
    double h = atof(argv[7]);
    void *lib = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    if (!lib) { fprintf(stderr, "%s\n", dlerror()); return 1; }
    LOAD(Instantiate) LOAD(FreeInstance) LOAD(SetupExperiment) LOAD(EnterInitializationMode)
    LOAD(ExitInitializationMode) LOAD(EnterContinuousTimeMode) LOAD(GetContinuousStates)
    LOAD(SetContinuousStates) LOAD(GetDerivatives) LOAD(SetTime) LOAD(DoStep) LOAD(Terminate)
    fmi2CallbackFunctions callbacks = {logger, calloc, free, NULL, NULL};

    fmi2Component c = Instantiate("me", fmi2ModelExchange, argv[3], uri, &callbacks, fmi2False, fmi2False);
    if (!c || SetupExperiment(c, fmi2False, 0, 0, fmi2False, 0) > fmi2Warning ||
        EnterInitializationMode(c) > fmi2Warning || ExitInitializationMode(c) > fmi2Warning) return 1;
    /* FMI 2.0: after initialisation a Model Exchange FMU is in event mode */
    fmi2Status (*NewDiscreteStates)(fmi2Component, fmi2EventInfo *) =
        (fmi2Status (*)(fmi2Component, fmi2EventInfo *))dlsym(lib, "fmi2NewDiscreteStates");
    fmi2EventInfo info = {0};
    info.newDiscreteStatesNeeded = fmi2True;
    while (info.newDiscreteStatesNeeded) if (NewDiscreteStates(c, &info) > fmi2Warning) return 1;
    if (EnterContinuousTimeMode(c) > fmi2Warning) return 1;
    double x[256], dx[256];
    if (n > 256 || GetContinuousStates(c, x, n) > fmi2Warning) return 1;
    if (n == 0) {
        printf("derivatives nan\n");  /* no states: nothing to time */
    } else {
        double start = now();
        for (long k = 0; k < evaluations; k++) {
            x[0] += (k & 1) ? 1e-9 : -1e-9;
            if (SetTime(c, 1e-9 * (double)k) > fmi2Warning || SetContinuousStates(c, x, n) > fmi2Warning ||
                GetDerivatives(c, dx, n) > fmi2Warning) return 1;
        }
        printf("derivatives %.1f\n", 1e9 * (now() - start) / (double)evaluations);
    }
    Terminate(c);
    FreeInstance(c);

    c = Instantiate("cs", fmi2CoSimulation, argv[3], uri, &callbacks, fmi2False, fmi2False);
    if (!c || SetupExperiment(c, fmi2False, 0, 0, fmi2False, 0) > fmi2Warning ||
        EnterInitializationMode(c) > fmi2Warning || ExitInitializationMode(c) > fmi2Warning) return 1;
    double start = now();
    for (long k = 0; k < steps; k++)
        if (DoStep(c, (double)k * h, h, fmi2True) > fmi2Warning) return 1;
    printf("dostep %.2f\n", 1e6 * (now() - start) / (double)steps);
    Terminate(c);
    FreeInstance(c);
    dlclose(lib);
    return 0;
}
