#ifndef FATCONTROLLER_CONFIG_H
#define FATCONTROLLER_CONFIG_H

/* FatController: the FAT adaptive force-tracking impedance controller as an FMI 2.0
   co-simulation FMU. Model identifier and token (modelDescription.xml says the same). */

#define MODEL_IDENTIFIER FatController
/* MODEL_GUID: in fc_start.h, written by the export (a hash of the sources and start values) */
#include "fc_start.h"

#endif
