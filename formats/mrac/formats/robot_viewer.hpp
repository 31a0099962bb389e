// The robot in motion on the report page (issue 14 item 5): an animated 3-D stick figure drawn on a
// <canvas> by one inline script (no network: the page's Content-Security-Policy forbids any fetch), with
// play, pause and a scrub slider; the actor's retargeted landmarks beside it; the ZMP (filtered, and the
// reference's as a ring) and the support polygon on the floor.
//
// The figure is the snapshots' (robot_snapshots.hpp): every body's joint origin joined to its parent's
// (the forward kinematics of the recorded q), the task frames joined to their body, the soles as
// polygons. The actor (LandmarkTrack: pelvis, chest, head, shoulders, elbows, hands, hips, knees,
// ankles) stands beside the robot, shifted by 0.7 of the robot's standing height to its left (+y), at
// the same time of the output (its frame 0 at the clip's start; not drawn during the lead-in and past
// the clip's last frame).
//
// Bounded for long clips: at most `max_frames` frames at most `max_fps` a second (a longer clip is
// sampled more sparsely), positions in whole millimetres, each frame as the difference to the one
// before: about 0.1 kB per frame for a 35-body robot.
//
// What tests and readers may look for: <section id="viewer"> with data-frames (the frames kept) and
// data-fps; the canvas <canvas id="viewer_canvas">, which the script gives data-frame (the frame
// drawn), data-t (its time, s) and data-drawn="true" after drawing; <button id="viewer_play">,
// <input id="viewer_slider" type="range">; the URL fragment #t=SECONDS shows that time, paused (and
// scrolls the viewer into view); #t=SECONDS&labels=0 without the texts and the controls, over the page
// at its top left (the figure alone: what tests/browser/check_report.sh compares between two times).
#pragma once

#include <ostream>
#include <vector>

#include "mrac/mocap/landmarks.hpp"
#include "mrac/pipeline/clip_result.hpp"
#include "mrac/robot.hpp"

namespace mrac::formats {

struct ViewerOptions {
  double max_fps = 25;  // frames a second at most
  int max_frames = 600;  // frames at most (a clip longer than max_frames / max_fps is sampled sparser)
};

/// The viewer's section (heading, canvas, controls, caption, data and script) for `r` on `robot`;
/// `actor` (may be null or empty: then the robot alone) on the same time axis. Nothing for an empty
/// result. Throws std::invalid_argument for a q that does not fit the robot.
/// `step` (may be null: row i is step i) gives the output's step of each row of `r` when `r` holds a
/// selection of an output of `steps` steps (the report page's rows, page_record.hpp): its rows must
/// include viewerSteps(steps, r.rate, options).
void writeRobotViewer(std::ostream& o, const Robot& robot, const ClipResult& r, const LandmarkTrack* actor,
                      const ViewerOptions& options = {}, const std::vector<int>* step = nullptr, int steps = 0);

/// The steps the viewer draws of an output of `steps` steps at `rate` Hz (every `stride`-th, rounded):
/// at most max_frames of them and max_fps a second. `stride` (may be null): the steps between frames.
std::vector<int> viewerSteps(int steps, double rate, const ViewerOptions& options = {}, double* stride = nullptr);

/// The page's Content-Security-Policy <meta>: nothing fetched (default-src 'none'), the inline style
/// and script allowed.
extern const char* const kReportCsp;

}  // namespace mrac::formats
