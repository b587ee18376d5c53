"""OpenCue: a plan as an OpenCue job spec (XML, cjsl DTD 1.12), for `cueadmin`/cuesubmit to load.

One layer per stage; OpenCue does the chunking itself (<range>, <chunk>) and substitutes its
tokens (#IFRAME#, #ZFRAME#, #FRAMESPEC#) in each layer's command. Tiles become one render layer
per tile and a merge layer that waits FRAME_BY_FRAME on each of them.
"""
import shlex
from xml.sax.saxutils import escape

from .frames import FRAME_PATTERN, format_frame_range
from .plan import THREADS, frame_file, photon_options, tile_path

DTD = '<!DOCTYPE spec PUBLIC "SPI Cue  Specification Language" "http://localhost:8080/spcue/dtd/cjsl-1.12.dtd">'


def _cmd(argv):
    return " ".join(a if a in ("#IFRAME#", "#FRAMESPEC#") else shlex.quote(str(a))
                    for a in argv if a is not THREADS)


def _layer(name, argv, frames, chunk, cores, memory_kb):
    xml = ['      <layer name="%s" type="Render">' % name,
           "        <cmd>%s</cmd>" % escape(_cmd(argv)),
           "        <range>%s</range>" % format_frame_range(frames),
           "        <chunk>%d</chunk>" % chunk,
           "        <cores>%d</cores>" % max(cores, 1)]
    if memory_kb:
        xml.append("        <memory>%d</memory>" % memory_kb)
    xml += ["        <services><service>shell</service></services>", "      </layer>"]
    return xml


def job_spec(name, scene, binary, output, frames, chunk, tiles=1, extra_args=(), tile_dir="",
             show="vdb_photon", shot="default", user="render", cores=1, memory_kb=0,
             native_frames=False, photon_dir=""):
    """The job spec text.

    OpenCue runs a layer's command once per chunk. With a vdb_photon that has `render --frames`
    (native_frames) that command renders the chunk's frames (#FRAMESPEC#) into the output
    pattern; otherwise it renders one frame (#IFRAME#, #ZFRAME# in names) and the chunk is 1.
    Merges are one frame a command."""
    extra = list(extra_args)
    base = [binary, "render", scene]
    if native_frames:
        frame_args, name_of, render_chunk = ["--frames", "#FRAMESPEC#"], (lambda p: p), chunk
    else:
        frame_args, name_of, render_chunk = ["--frame", "#IFRAME#"], cue_path, 1
    layers, depends = [], []
    if tiles == 1:
        argv = base + ["-o", name_of(output)] + frame_args + extra
        layers += _layer("render", argv, frames, render_chunk, cores, memory_kb)
    else:
        if photon_dir:  # one photon map a frame, for all its tiles
            argv = [binary, "photons", scene, "-o",
                    name_of(frame_file(photon_dir, output, None, ".photons"))] + frame_args
            layers += _layer("photons", argv + photon_options(extra), frames, render_chunk,
                             cores, memory_kb)
        for t in range(tiles):
            tile = name_of(tile_path(tile_dir, output, None, t, tiles))
            argv = base + ["-o", tile] + frame_args + ["--tile", "%d/%d" % (t + 1, tiles)]
            if photon_dir:
                argv += ["--photon-map", name_of(frame_file(photon_dir, output, None, ".photons"))]
                depends.append(("render_tile%d" % (t + 1), "photons"))
            layers += _layer("render_tile%d" % (t + 1), argv + extra, frames, render_chunk, cores,
                             memory_kb)
            depends.append(("merge", "render_tile%d" % (t + 1)))
        parts = [cue_path(tile_path(tile_dir, output, None, t, tiles)) for t in range(tiles)]
        layers += _layer("merge", [binary, "merge"] + parts + ["-o", cue_path(output)], frames,
                         1, 1, 0)
    xml = ['<?xml version="1.0"?>', DTD, "<spec>",
           "  <show>%s</show>" % escape(show), "  <shot>%s</shot>" % escape(shot),
           "  <user>%s</user>" % escape(user),
           '  <job name="%s">' % escape(name), "    <paused>False</paused>",
           "    <maxretries>2</maxretries>", "    <autoeat>False</autoeat>", "    <layers>"]
    xml += layers
    xml += ["    </layers>", "  </job>"]
    if depends:
        xml.append("  <depends>")
        for layer, on in depends:
            xml += ['    <depend type="FRAME_BY_FRAME" anyframe="False">',
                    "      <depjob>%s</depjob>" % escape(name),
                    "      <deplayer>%s</deplayer>" % layer,
                    "      <onjob>%s</onjob>" % escape(name),
                    "      <onlayer>%s</onlayer>" % on, "    </depend>"]
        xml.append("  </depends>")
    xml += ["</spec>", ""]
    return "\n".join(xml)


def cue_path(path):
    """A file name with its frame pattern as OpenCue tokens: 4-digit padding (####, %04d, $F4) is
    #ZFRAME#, no padding (%d, $F, #) #IFRAME#; other widths stay for vdb_photon to expand."""
    def one(m):
        text = m.group(0)
        width = (len(text) if text.startswith("#") else
                 int(m.group(2) or 0) if text.startswith("%") else int(m.group(3) or 0))
        if width == 4 and (not text.startswith("%") or m.group(1)):
            return "#ZFRAME#"
        if width <= 1:
            return "#IFRAME#"
        return text
    return FRAME_PATTERN.sub(one, path)
