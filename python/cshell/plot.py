"""Charts of series y(x) drawn by the library (cshell/plot.h), for use without matplotlib."""
from ctypes import byref

from . import _lib
from ._lib import lib


def plot(series, path=None, title=None, xlabel=None, ylabel=None, log_y=False, width=1000, height=600):
    """Draw series [(x, y, label), ...] into a PNG (cs_plot_png): written to path, or returned as
    bytes when path is None."""
    keep = []
    arr = (_lib.cs_plot_series * len(series))()
    for s, (x, y, label) in zip(arr, series):
        xx, yy = _lib.as_doubles(x), _lib.as_doubles(y)
        if xx.size != yy.size:
            raise _lib.InvalidError(_lib.ERR_INVALID, "plot: series %r: %d x values, %d y values" %
                                    (label, xx.size, yy.size))
        keep += [xx, yy]
        s.label = None if label is None else label.encode()
        s.count, s.x, s.y = xx.size, _lib.dptr(xx), _lib.dptr(yy)
        s.color[:] = [-1, -1, -1]
    d = lib.cs_plot_def_default()
    d.width, d.height, d.log_y = width, height, log_y
    d.title, d.xlabel, d.ylabel = [None if t is None else t.encode() for t in (title, xlabel, ylabel)]

    def write(p):
        _lib.call(lib.cs_plot_png, _lib.cstr(p), arr, len(series), byref(d))
    if path is not None:
        write(path)
        return None
    return _lib.png_bytes(write)
