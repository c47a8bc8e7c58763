/* cshell — simulation, design and fabrication of C-shells (deployable gridshells of
 * curved elastic beams). Umbrella header: include this one. */
#ifndef CSHELL_H
#define CSHELL_H

#include "cshell/base.h"
#include "cshell/deploy.h"
#include "cshell/design.h"
#include "cshell/design_opt.h"
#include "cshell/design_optimize.h"
#include "cshell/design_edit.h"
#include "cshell/design_family.h"
#include "cshell/design_family_def.h"
#include "cshell/design_format.h"
#include "cshell/design_terms.h"
#include "cshell/fab.h"
#include "cshell/io.h"
#include "cshell/linkage.h"
#include "cshell/linkage_format.h"
#include "cshell/linkage_obj.h"
#include "cshell/linkage_picture.h"
#include "cshell/mesh_export.h"
#include "cshell/newton.h"
#include "cshell/optimizer.h"
#include "cshell/plot.h"
#include "cshell/render.h"
#include "cshell/rod.h"
#include "cshell/scenario.h"
#include "cshell/scenario_format.h"
#include "cshell/scenario_picture.h"
#include "cshell/section.h"
#include "cshell/section_json.h"
#include "cshell/sparse.h"
#include "cshell/stress.h"
#include "cshell/target.h"
#include "cshell/trimesh.h"
#include "cshell/trimesh_format.h"

#endif
