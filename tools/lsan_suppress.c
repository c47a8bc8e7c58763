/* LeakSanitizer settings of the cshell programs (the tool, the tests, the benchmarks), linked
 * into each of them by the Makefile; the library itself defines no sanitizer hooks.
 *
 * fontconfig (behind cairo's text) keeps its configuration and font patterns for the life of
 * the process, and cairo offers no call that releases them. These hooks of LeakSanitizer
 * (sanitizer/lsan_interface.h) are read only by sanitized builds. */
const char *__lsan_default_suppressions(void);
const char *__lsan_default_suppressions(void) { return "leak:libfontconfig.so\n"; }
const char *__lsan_default_options(void);
const char *__lsan_default_options(void) { return "print_suppressions=0"; }
