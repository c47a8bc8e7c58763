/* Helpers shared between the kit's library files (cshell/kit.h). */
#ifndef CSHELL_KIT_INTERNAL_H
#define CSHELL_KIT_INTERNAL_H

#include "cshell/kit.h"

/* The rest and deployed equilibrium solves' options: the def's Newton options with gtol_abs raised to
 * 1e-11 Y V0 / Σ l̄ (cs_kit_rational_def.newton). */
cs_newton_def csi_kit_rational_newton_def(const cs_kit_rational *r);
/* The largest half joint edge of the pieces: every length of q̃ must exceed it. */
double csi_kit_rational_min_length(const cs_kit_rational *r);

#endif
