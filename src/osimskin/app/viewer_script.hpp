// Scripted input for `osimskin view --script`, so tests and scripts drive the window as a user
// would. A script is commands separated by ';' or new lines (`#` starts a comment); "@FILE"
// reads the script from FILE. Commands run in order between window frames; those marked (waits)
// let frames be drawn before the next command runs:
//
//   play [N]           play for N window frames (default 30) by the wall clock, then pause (waits)
//   wait [N]           draw N frames, changing nothing (default 1) (waits)
//   pause | resume     stop / start playback
//   frame N            go to motion row N (0-based)      time T      go to T seconds
//   step [N]           N frames forward (negative: back; default 1)
//   speed X            playback speed                    loop on|off
//   toggle|show|hide L a layer or panel: skin, bones, muscles, markers, joints, floor,
//                      wireframe, normals, follow, gui, help, hover
//   key NAME           a key press, as typed: space, left, right, up, down, home, end, tab, esc,
//                      f1, a single character (1, 2, p, ...), shift+NAME
//   camera P           front, side, back, top or reset
//   orbit DAZ DEL      degrees        zoom F (distance times F)        pan DX DY (view heights)
//   stage S            template, fitted, lbs, dqs or scape (the skin's stage; the last three
//                      rebuild the deformer)
//   layout L           skin, overlay or side-by-side
//   set NAME VALUE     max-measure N (C_maxMeasure), max-dist M (C_maxDist), colour-mode
//                      map|paper, colour-map NAME, scale force|activation, opacity 0..1,
//                      falloff on|off
//   muscles PATTERN    show only these muscles (comma-separated names, * wildcards; "all")
//   select MUSCLE      the muscle whose activation curve is plotted
//   hover X Y          put the mouse at window pixel X, Y (the hover list of muscles)
//   screenshot FILE    the current view to a PNG, as `render` draws it: legend and time caption,
//                      no controls (waits one frame)
//   window-shot FILE   the whole window with its controls to a PNG (waits one frame)
//   record FILE        start recording the view to an MP4          stop   stop recording
//   reload             reload the input files now
//   stats              print the frame rate so far (stderr; with --json it is in the summary)
//   quit               close the window
#pragma once

#include <string>
#include <vector>

namespace osimskin::app::viewer {

struct ScriptCommand {
  std::string verb;
  std::vector<std::string> args;
  std::string text;  // as written, for messages
};

// Parses and checks a script (verbs, argument counts, numbers); InputError (where "--script")
// naming the bad command and the accepted ones.
std::vector<ScriptCommand> parse_script(const std::string& text);

// Key names of the `key` command -> GLFW key code and modifiers (GLFW_MOD_SHIFT); false if unknown.
bool key_from_name(const std::string& name, int& key, int& mods);

}  // namespace osimskin::app::viewer
