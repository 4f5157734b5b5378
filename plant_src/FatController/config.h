#ifndef FATCONTROLLER_CONFIG_H
#define FATCONTROLLER_CONFIG_H

/* FatController: the FAT adaptive force-tracking impedance controller as an FMI 2.0
   co-simulation FMU. Model identifier and token (modelDescription.xml says the same). */

#define MODEL_IDENTIFIER FatController
#define MODEL_GUID "{5f0c2a8e-93d4-4c1b-a6e2-7b3f1d9c4e60}"

#endif
