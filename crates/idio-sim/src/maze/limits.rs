//! What a maze file may be: its size, its reach, the tolerances of its doors and the grid
//! work its checks may take. Apart from the validation, so that the checks, the course search
//! and the importers share one home for each limit.

/// The largest maze file read, bytes. A 10,000-obstacle maze is well under 2 MB.
pub const MAX_MAZE_BYTES: u64 = 8 * 1024 * 1024;
/// A door's jambs must lie within this distance of solid geometry, metres.
pub const JAMB_TOLERANCE: f64 = 0.05;
/// A door's marker centre must lie within this distance of its opening segment, metres.
pub const MARKER_MAX_OFFSET: f64 = 0.5;
/// The closed-boundary check floods the free space with a disc of this radius (below half
/// the robot's width, so any gap the robot could use is found), metres.
pub const BOUNDARY_PROBE_RADIUS: f64 = 0.12;
/// Grid cell of the closed-boundary flood, metres.
pub const BOUNDARY_GRID: f64 = 0.05;
/// Every coordinate, and every point a solid, a marker or a closing wall reaches, lies within
/// this distance of the origin on each axis, metres. Rapier and parry run in f32, whose
/// resolution at 1000 m is 0.06 mm (0.1 mm or better everywhere inside): a world shifted far
/// from the origin is refused by name rather than run with coarse physics, and nothing
/// reaches f32's overflow inside parry.
pub const MAX_COORDINATE: f64 = 1000.0;
/// The smallest size (thickness, box side, radius, marker size) accepted, metres: below it
/// f32 physics cannot tell the shape from nothing.
pub const MIN_SIZE: f64 = 1e-4;
/// The most grid cells the course check of a maze with doors may take (each costs a distance
/// query): about 100 m x 100 m at 5 cm, a few seconds of checking at most. An open world's
/// free-area fraction is measured on a coarser grid of at most as many cells.
pub const MAX_GRID_CELLS: usize = 1 << 22;
/// The most distance queries the closed-world check may make, one per block of its quadtree
/// (it refines blocks of cells only along the edge of the free space it floods,
/// `maze::closure`), and it may hold at most twice as many blocks (20 bytes each): a few
/// seconds and a few hundred MB at most. Stage's largest floorplan (`SFU.world`, 1200 m x
/// 600 m, 3,870 boxes) takes 1.0 million queries and 1.2 million blocks, `hospital.world`
/// 0.13 million.
pub const MAX_CLOSURE_QUERIES: usize = 1 << 23;
/// The most doors a maze may have.
pub const MAX_DOORS: usize = 256;
/// The most solids (walls, boxes, polygons, discs) a maze may have, checked before anything
/// is built: eight times what the largest of Stage's bundled worlds needs (`hospital.png`,
/// 6,185 boxes), and few enough that any maze of them, however piled, validates in a second
/// or so (`docs/sim.md`).
pub const MAX_SOLIDS: usize = 50_000;
