#pragma once
// Rooms and furniture placement at step 0.
//
// Room frame (the scan frame): interior x in [-width/2, width/2], z in [-depth/2, depth/2], floor top at
// y = 0, walls outside the interior, no ceiling (so the handheld camera is never blocked from above).
// Walls are numbered 0: z = -depth/2, 1: x = +width/2, 2: z = +depth/2, 3: x = -width/2.
// Furniture comes in natural groups (table with chairs, bed with night stands and lamps, sofa with a low
// table, desk with chair and things on it), against walls where natural. No two objects interpenetrate:
// every pair of oriented boxes (template bounds turned by the pose's yaw) is separated by the margin,
// except an object resting on its carrier (its box starts where the carrier's top is).
#include <cstdint>
#include <span>
#include <vector>

#include "engine/synth/furniture.h"

namespace rescan::synth {

struct IntRange {
  int min = 0, max = 0;  // inclusive
  int draw(Rng& rng) const { return max <= min ? min : min + static_cast<int>(rng.index(static_cast<std::uint64_t>(max - min + 1))); }
};

struct Room {
  float width = 4.f, depth = 4.f, height = 2.5f;  // interior, metres
  float wall_thickness = 0.1f;                     // metres
};

// One object of one step.
struct ObjectState {
  std::int32_t instance = 0;            // raw instance_idx; the same physical object keeps it in every step
  int template_index = 0;               // into the scene's templates
  Pose pose;                            // object frame -> scan frame
  std::int32_t carrier = kNoInstance;   // the instance this one rests on (it moves and vanishes with it)
};

// An oriented box on the floor plane with a height range: a template's bounds placed by a pose.
struct ObjectBox {
  Eigen::Vector2f center = Eigen::Vector2f::Zero();  // (x, z), metres
  Eigen::Vector2f axis_x = Eigen::Vector2f::UnitX(); // unit (x, z) direction of the box's first side
  Eigen::Vector2f half = Eigen::Vector2f::Zero();    // half-sizes along axis_x and its perpendicular
  float y0 = 0.f, y1 = 0.f;                          // height range, metres
};

ObjectBox objectBox(const Template& t, const Pose& pose);
// True when the height ranges overlap by more than 1 mm and the footprints come closer than `margin`
// metres (separating-axis test on the two rectangles).
bool boxesOverlap(const ObjectBox& a, const ObjectBox& b, float margin);
// True when the footprint lies inside the room interior shrunk by `margin`.
bool insideRoom(const ObjectBox& box, const Room& room, float margin);
// Structure that bounds the room instead of standing in it: wall, floor, door, window, picture.
bool isRoomStructure(const Template& t);

// Pose of a template whose back (-Z side of its bounds) faces wall `wall` at `gap` metres from it,
// shifted `along` metres along the wall from its middle, at height `y`.
Pose wallPose(const Room& room, int wall, const Template& t, float along, float gap, float y = 0.f);
float wallLength(const Room& room, int wall);  // interior length

// Whether `template_index` at `pose` fits among `objects`: inside the room (furniture only), clear of the
// keep-out boxes (door swing areas) and of every object except room structure, itself and those whose
// instance is in `ignore` (a carried object is also not tested against its carrier `carrier`).
bool poseFits(const std::vector<Template>& templates, std::span<const ObjectState> objects, const Room& room,
              std::span<const ObjectBox> keep_out, int template_index, const Pose& pose,
              std::span<const std::int32_t> ignore, std::int32_t carrier, float margin);

struct RoomParams {
  float min_width = 3.f, max_width = 10.f;   // metres
  float min_depth = 3.f, max_depth = 10.f;
  float min_height = 2.4f, max_height = 2.8f;
  float wall_thickness = 0.1f;
  IntRange doors{1, 2}, windows{0, 2}, pictures{0, 2};
  IntRange dining_sets{0, 1};
  IntRange dining_chairs{2, 6};              // per dining set, all one template
  IntRange beds{0, 1};                       // each with 1-2 night stands and lamps
  IntRange lounges{0, 1};                    // sofa + low table (+ floor lamp)
  IntRange desks{0, 2};                      // desk + office chair + things on the desk; one template each
  IntRange cabinets{0, 2}, bookshelves{0, 2}, counters{0, 1};
  IntRange boxes{0, 3}, others{0, 2}, floor_lamps{0, 1};
  float margin = 0.03f;                      // metres between footprints
  int attempts = 150;                        // tries per group before it is skipped
  // The clutter of real rooms (all off by default; the cluttered presets turn them on). Nothing below
  // draws a random number while it is off, so rooms of the other presets do not change.
  float l_shape_probability = 0.f;           // a solid block of wall cuts a corner off: an L-shaped room
  float l_shape_min = 0.3f, l_shape_max = 0.45f;  // size of that block, share of the room's width and depth
  IntRange fittings{0, 0};                   // fixed fittings against walls, in turn: refrigerator, sink,
                                             // toilet, bathtub (the first drawn at random)
  IntRange shelves{0, 0};                    // open shelves against walls, props on every board
  IntRange televisions{0, 0}, whiteboards{0, 0};  // on walls
  IntRange props_per_support{0, 0};          // small things on each support surface (desk, table, night
                                             // stand, counter, cabinet, bed, sofa, each board of shelves)
  IntRange floor_props{0, 0};                // bags, bins, plants, boxes on the floor
  IntRange clutter{0, 0};                    // unannotated things (class 0, no instance id in the scans)
  float clutter_on_support = 0.5f;           // share of them resting on a support (they move with it)
  float prop_copy_probability = 0.4f;        // a prop is one more copy of a template already in the room
  // Room size and object counts held to what a scan of it should hold (all off by default):
  float min_surface = 0.f, max_surface = 0.f;  // m², floor plus walls: when max_surface > 0 the drawn width
                                             // and depth are scaled (aspect kept, then clamped to their
                                             // ranges) to a surface drawn in this range, since the points
                                             // of a scan grow with it
  IntRange objects{0, 0};                    // annotated objects a room (not walls, floor, clutter): props
                                             // go round the support levels, one a level a round (up to
                                             // props_per_support.max rounds), then onto the floor, until
                                             // the drawn count is reached; {0, 0}: props_per_support only
  float small_prop_share = 1.f;              // at most this share of the objects count's props are small
  float small_prop_area = 0.3f;              // m²: a prop whose bounding box shows less (top and sides)
                                             // is small (a cup, bottle, keyboard, a few books)
  int class_budget = 0;                      // classes a room at most (walls and floor included): prop
                                             // kinds of classes beyond it are left out; 0: no limit
};

struct Layout {
  Room room;
  std::vector<Template> templates;
  std::vector<ObjectState> objects;          // step 0, instance ids 0..n-1
  std::vector<ObjectBox> keep_out;           // door swing areas, kept free of furniture
  std::int32_t next_instance = 0;            // first id not used yet
};

// A furnished room drawn from `rng`. Groups that do not fit after `attempts` tries are skipped.
Layout generateLayout(const RoomParams& params, Rng& rng);

}  // namespace rescan::synth
