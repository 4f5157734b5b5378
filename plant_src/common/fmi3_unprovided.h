/* The FMI 3.0 functions neither of fatcosim's FMUs provides (Model Exchange, Scheduled
   Execution, clocks, configuration mode, event mode, derivatives, dependencies), written once
   and included at the end of fmi3_entries.h (the FMI 3.0 entry points of both FMUs). Each
   exists, because an importer may look them all up, guards the state machine and returns
   fmi3Error. fmi3_entries.h defines ENTER_MASK(F, MASK) (declares `inst` and `fname`, refuses
   a call in a state outside MASK), NOT_PROVIDED(WHY), MASK_GET and MASK_NONE first. */

#ifndef FATCOSIM_FMI3_UNPROVIDED_H
#define FATCOSIM_FMI3_UNPROVIDED_H


fmi3Status fmi3GetNumberOfVariableDependencies(fmi3Instance instance,
                                               fmi3ValueReference valueReference,
                                               size_t *nDependencies) {
    ENTER_MASK(fmi3GetNumberOfVariableDependencies, ALL_STATES);
    (void)valueReference, (void)nDependencies;
    NOT_PROVIDED("the dependencies are in modelDescription.xml");
}

fmi3Status fmi3GetVariableDependencies(fmi3Instance instance, fmi3ValueReference dependent,
                                       size_t elementIndicesOfDependent[],
                                       fmi3ValueReference independents[],
                                       size_t elementIndicesOfIndependents[],
                                       fmi3DependencyKind dependencyKinds[],
                                       size_t nDependencies) {
    ENTER_MASK(fmi3GetVariableDependencies, ALL_STATES);
    (void)dependent, (void)elementIndicesOfDependent, (void)independents,
        (void)elementIndicesOfIndependents, (void)dependencyKinds, (void)nDependencies;
    NOT_PROVIDED("the dependencies are in modelDescription.xml");
}

#define NO_DERIVATIVES(F, WHY)                                                                     \
    fmi3Status F(fmi3Instance instance, const fmi3ValueReference unknowns[], size_t nUnknowns,     \
                 const fmi3ValueReference knowns[], size_t nKnowns, const fmi3Float64 seed[],      \
                 size_t nSeed, fmi3Float64 sensitivity[], size_t nSensitivity) {                   \
        ENTER_MASK(F, MASK_GET);                                                                   \
        (void)unknowns, (void)nUnknowns, (void)knowns, (void)nKnowns, (void)seed, (void)nSeed,     \
            (void)sensitivity, (void)nSensitivity;                                                 \
        NOT_PROVIDED(WHY);                                                                         \
    }

NO_DERIVATIVES(fmi3GetDirectionalDerivative, "providesDirectionalDerivatives = false")
NO_DERIVATIVES(fmi3GetAdjointDerivative, "providesAdjointDerivatives = false")

/* No structural parameters: configuration mode cannot be entered. */
fmi3Status fmi3EnterConfigurationMode(fmi3Instance instance) {
    ENTER_MASK(fmi3EnterConfigurationMode, Instantiated | StepMode);
    NOT_PROVIDED("this FMU has no structural parameters");
}

fmi3Status fmi3ExitConfigurationMode(fmi3Instance instance) {
    ENTER_MASK(fmi3ExitConfigurationMode, MASK_NONE);
    return fmi3Error;
}

/* Clocks: this FMU has none. DECLS is the parenthesized rest of the parameter list. */
#define UNPAREN(...) __VA_ARGS__
#define NO_CLOCKS(F, DECLS, ...)                                                                   \
    fmi3Status F(fmi3Instance instance, const fmi3ValueReference valueReferences[],                \
                 size_t nValueReferences, UNPAREN DECLS) {                                         \
        ENTER_MASK(F, ALL_STATES);                                                                 \
        (void)valueReferences, (void)nValueReferences, __VA_ARGS__;                                \
        NOT_PROVIDED("this FMU has no clocks");                                                    \
    }

NO_CLOCKS(fmi3GetClock, (fmi3Clock values[]), (void)values)
NO_CLOCKS(fmi3SetClock, (const fmi3Clock values[]), (void)values)
NO_CLOCKS(fmi3GetIntervalDecimal, (fmi3Float64 intervals[], fmi3IntervalQualifier qualifiers[]),
          (void)intervals, (void)qualifiers)
NO_CLOCKS(fmi3GetIntervalFraction,
          (fmi3UInt64 counters[], fmi3UInt64 resolutions[], fmi3IntervalQualifier qualifiers[]),
          (void)counters, (void)resolutions, (void)qualifiers)
NO_CLOCKS(fmi3GetShiftDecimal, (fmi3Float64 shifts[]), (void)shifts)
NO_CLOCKS(fmi3GetShiftFraction, (fmi3UInt64 counters[], fmi3UInt64 resolutions[]),
          (void)counters, (void)resolutions)
NO_CLOCKS(fmi3SetIntervalDecimal, (const fmi3Float64 intervals[]), (void)intervals)
NO_CLOCKS(fmi3SetIntervalFraction, (const fmi3UInt64 counters[], const fmi3UInt64 resolutions[]),
          (void)counters, (void)resolutions)
NO_CLOCKS(fmi3SetShiftDecimal, (const fmi3Float64 shifts[]), (void)shifts)
NO_CLOCKS(fmi3SetShiftFraction, (const fmi3UInt64 counters[], const fmi3UInt64 resolutions[]),
          (void)counters, (void)resolutions)

fmi3Status fmi3ActivateModelPartition(fmi3Instance instance, fmi3ValueReference clockReference,
                                      fmi3Float64 activationTime) {
    ENTER_MASK(fmi3ActivateModelPartition, MASK_NONE);
    (void)clockReference, (void)activationTime;
    return fmi3Error;
}

/* Event mode only (and Model Exchange): never reachable here. */
fmi3Status fmi3EvaluateDiscreteStates(fmi3Instance instance) {
    ENTER_MASK(fmi3EvaluateDiscreteStates, MASK_NONE);
    return fmi3Error;
}

fmi3Status fmi3UpdateDiscreteStates(fmi3Instance instance, fmi3Boolean *discreteStatesNeedUpdate,
                                    fmi3Boolean *terminateSimulation,
                                    fmi3Boolean *nominalsOfContinuousStatesChanged,
                                    fmi3Boolean *valuesOfContinuousStatesChanged,
                                    fmi3Boolean *nextEventTimeDefined,
                                    fmi3Float64 *nextEventTime) {
    ENTER_MASK(fmi3UpdateDiscreteStates, MASK_NONE);
    (void)discreteStatesNeedUpdate, (void)terminateSimulation,
        (void)nominalsOfContinuousStatesChanged, (void)valuesOfContinuousStatesChanged,
        (void)nextEventTimeDefined, (void)nextEventTime;
    return fmi3Error;
}

/* Model Exchange: an instance of this FMU is never a Model Exchange one. */
fmi3Status fmi3EnterContinuousTimeMode(fmi3Instance instance) {
    ENTER_MASK(fmi3EnterContinuousTimeMode, MASK_NONE);
    return fmi3Error;
}

fmi3Status fmi3CompletedIntegratorStep(fmi3Instance instance,
                                       fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi3Boolean *enterEventMode,
                                       fmi3Boolean *terminateSimulation) {
    ENTER_MASK(fmi3CompletedIntegratorStep, MASK_NONE);
    (void)noSetFMUStatePriorToCurrentPoint, (void)enterEventMode, (void)terminateSimulation;
    return fmi3Error;
}

fmi3Status fmi3SetTime(fmi3Instance instance, fmi3Float64 time) {
    ENTER_MASK(fmi3SetTime, MASK_NONE);
    (void)time;
    return fmi3Error;
}

#define ME_ARRAY(F, TYPE, NAME)                                                                    \
    fmi3Status F(fmi3Instance instance, TYPE NAME[], size_t n) {                                   \
        ENTER_MASK(F, MASK_NONE);                                                                  \
        (void)NAME, (void)n;                                                                       \
        return fmi3Error;                                                                          \
    }

ME_ARRAY(fmi3SetContinuousStates, const fmi3Float64, continuousStates)
ME_ARRAY(fmi3GetContinuousStateDerivatives, fmi3Float64, derivatives)
ME_ARRAY(fmi3GetEventIndicators, fmi3Float64, eventIndicators)
ME_ARRAY(fmi3GetContinuousStates, fmi3Float64, continuousStates)
ME_ARRAY(fmi3GetNominalsOfContinuousStates, fmi3Float64, nominals)

fmi3Status fmi3GetNumberOfEventIndicators(fmi3Instance instance, size_t *nEventIndicators) {
    ENTER_MASK(fmi3GetNumberOfEventIndicators, MASK_NONE);
    (void)nEventIndicators;
    return fmi3Error;
}

fmi3Status fmi3GetNumberOfContinuousStates(fmi3Instance instance, size_t *nContinuousStates) {
    ENTER_MASK(fmi3GetNumberOfContinuousStates, MASK_NONE);
    (void)nContinuousStates;
    return fmi3Error;
}

#endif
