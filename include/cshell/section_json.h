/* cshell — ElasticRods cross-section JSON files (the cross-section of an OBJ line graph
 * linkage, cshell/linkage_obj.h). */
#ifndef CSHELL_SECTION_JSON_H
#define CSHELL_SECTION_JSON_H

#include "cshell/base.h"
#include "cshell/section.h"

#ifdef __cplusplus
extern "C" {
#endif

/* A cross-section file {"type": "Rectangle", "young": E, "poisson": ν, "params": [w, h]}
 * (exactly these keys; only the Rectangle type is read: width w along d1, height h along d2,
 * in the file's length unit). */
typedef struct cs_section_json {
    cs_section_def section; /* kind, width and height set, the rest defaults */
    double young;           /* E (file units) */
    double poisson;         /* ν, in (-1, 0.5) */
} cs_section_json;

/* Read a cross-section JSON file strictly ("<path>: <field>: <problem>" messages). */
cs_status cs_section_json_load(const char *path, cs_section_json *out, cs_error *err);
/* Same from text; source labels the messages. */
cs_status cs_section_json_parse(const char *text, const char *source, cs_section_json *out, cs_error *err);

#ifdef __cplusplus
}
#endif
#endif
