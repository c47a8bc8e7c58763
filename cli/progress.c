/* A progress line on a terminal: long Newton solves (a deployment step through a snap-through,
 * a flat state that buckles) show their iteration count and gradient norm on one line that is
 * redrawn in place, and erased before the regular per-step line. Quiet when stderr is not a
 * terminal, so that logs and tests see only the regular lines. */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "commands.h"

void cs_cli_progress_init(cs_cli_progress *p)
{
    const char *term = getenv("TERM");
    memset(p, 0, sizeof *p);
    p->tty = isatty(STDERR_FILENO) && !(term && !strcmp(term, "dumb"));
}

void cs_cli_progress_prefix(cs_cli_progress *p, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(p->prefix, sizeof p->prefix, fmt, ap);
    va_end(ap);
}

void cs_cli_progress_newton(void *ctx, int iteration, double energy, double grad_norm)
{
    (void)energy;
    cs_cli_progress *p = ctx;
    if (!p || !p->tty) return;
    double now = cs_clock_seconds();
    if (p->shown && now - p->last < 0.1) return; /* a redraw per iteration would flicker */
    /* \r and "erase to the end of the line" (ECMA-48 EL): the line is replaced, not appended */
    fprintf(stderr, "\r\033[K%s: Newton iteration %d, |g| %.3e", p->prefix, iteration, grad_norm);
    fflush(stderr);
    p->shown = true, p->last = now;
}

void cs_cli_progress_clear(cs_cli_progress *p)
{
    if (!p || !p->shown) return;
    fputs("\r\033[K", stderr);
    p->shown = false;
}
