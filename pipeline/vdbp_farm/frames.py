"""Frame ranges in OpenCue's FrameSet syntax and frame patterns in file names.

Frame ranges: comma-separated items, each
    N         one frame                      7
    A-B       A to B (descending if B < A)   1-100
    A-BxS     every S-th frame from A        1-100x2   -> 1, 3, 5, ...
    A-ByS     the frames A-BxS leaves out    1-10y3    -> 2, 3, 5, 6, 8, 9
    A-B:S     staggered: xS, then x(S-1), ... x1, each frame once
                                             1-10:3    -> 1, 4, 7, 10, 3, 5, 9, 2, 6, 8
Frames keep their order; a frame named twice is rendered once, at its first place (as
`vdb_photon render --frames` reads them, docs/farm.md).

File-name patterns (as in scene files, src/scene/scene_loader.cpp substituteFrame):
    ####  zero-padded to the number of #s    %04d / %d  printf style    $F4 / $F  Houdini style
"""
import re


class FrameRangeError(ValueError):
    """A frame range that does not parse."""


_ITEM = re.compile(r"^(-?\d+)(?:-(-?\d+)(?:([xy:])(\d+))?)?$")
MAX_FRAMES = 1000000


def parse_frame_range(spec):
    """Frames of an OpenCue frame range, in order, without repeats."""
    frames, seen = [], set()
    for part in spec.split(","):
        part = part.strip()
        m = _ITEM.match(part)
        if not m:
            raise FrameRangeError(
                "frame range '%s': '%s' is not N, A-B, A-BxS, A-ByS or A-B:S" % (spec, part))
        first = int(m.group(1))
        last = int(m.group(2)) if m.group(2) is not None else first
        step = int(m.group(4)) if m.group(4) is not None else 1
        if step < 1:
            raise FrameRangeError("frame range '%s': step %d in '%s' must be at least 1"
                                  % (spec, step, part))
        direction = 1 if last >= first else -1
        if abs(last - first) >= MAX_FRAMES:
            raise FrameRangeError("frame range '%s': '%s' names more than %d frames"
                                  % (spec, part, MAX_FRAMES))
        run = list(range(first, last + direction, direction))
        if m.group(3) == ":":
            items = [f for s in range(step, 0, -1) for f in run[::s]]
        elif m.group(3) == "y":
            stepped = set(run[::step])
            items = [f for f in run if f not in stepped]
        else:
            items = run[::step]
        for f in items:
            if f not in seen:
                seen.add(f)
                frames.append(f)
        if len(frames) > MAX_FRAMES:
            raise FrameRangeError("frame range '%s' names more than %d frames" % (spec, MAX_FRAMES))
    if not frames:
        raise FrameRangeError("frame range '%s' has no frames" % spec)
    return frames


def format_frame_range(frames):
    """The shortest plain spelling (N, A-B, A-BxS items) of a frame list, in its order."""
    items, i = [], 0
    while i < len(frames):
        j = i + 1
        if j < len(frames):
            step = frames[j] - frames[i]
            while j + 1 < len(frames) and frames[j + 1] - frames[j] == step:
                j += 1
            if (step == 1 and j > i) or (step > 1 and j - i >= 2):
                items.append("%d-%d" % (frames[i], frames[j]) if step == 1
                             else "%d-%dx%d" % (frames[i], frames[j], step))
                i = j + 1
                continue
        items.append(str(frames[i]))
        i += 1
    return ",".join(items)


def chunks(frames, size):
    """Consecutive groups of `size` frames (the last may be shorter), as OpenCue chunks them."""
    if size < 1:
        raise FrameRangeError("chunk size %d must be at least 1" % size)
    return [frames[i:i + size] for i in range(0, len(frames), size)]


FRAME_PATTERN = re.compile(r"#+|%(0?)(\d{0,2})d|\$F([1-9]?)")


def has_frame_pattern(path):
    return FRAME_PATTERN.search(path) is not None


def substitute_frame(path, frame):
    """`path` with every frame pattern replaced by `frame`."""
    def one(m):
        text = m.group(0)
        if text.startswith("#"):
            return "%0*d" % (len(text), frame)
        if text.startswith("%"):
            width = int(m.group(2)) if m.group(2) else 0
            return ("%0*d" if m.group(1) else "%*d") % (width, frame)
        return "%0*d" % (int(m.group(3)) if m.group(3) else 0, frame)
    return FRAME_PATTERN.sub(one, path)
