/* montezuma-like: a pyramid of one-screen rooms for the XC-8 console (CC0, roms-free-levels/LICENSE;
 * our own design and art). docs/montezuma-like.md describes the rooms, controls, scoring and the
 * RAM map the Env exposes as info.
 *
 * The player walks, jumps a fixed arc (fire, with left/right for a sideways jump), climbs ladders
 * (up/down) and ropes (grabbed only in a jump), and dies from a fall of more than 24 pixels, from
 * fire, from a laser gate while it is on and from a rolling skull. Keys open the doors of their
 * colour (a door consumes its key). Points: key 100, door 300, jewel 1000. Five lives; the fifth
 * death ends the game. A life restarts where the player first stood in the room it died in.
 * Randomness (laser phase, skull start) comes only from the SEED register. Every frame ends with
 * HALT; a room change redraws the map in the same frame. */
#include "console.h"
#include "rooms.h"
#include "tiles.h"

/* ---- info values (non-static: xcart-pack finds them in the label file) ------------------------ */
unsigned char room;
unsigned char player_x;
unsigned char player_y;
unsigned char inventory; /* bits 0-1 red keys, 2-3 blue keys, 4-5 green keys (counts 0..3) */
unsigned char lives;
unsigned int score;
unsigned char game_over;
unsigned char mode; /* MODE_* */
unsigned char skull_x;
unsigned char laser_on;
unsigned long taken; /* bit i: object i (rooms.h) collected or opened */
unsigned char warp;  /* test hook, never written by the game: a RAM poke of room + 1 teleports */

#define MODE_GROUND 0
#define MODE_CLIMB 1
#define MODE_ROPE 2
#define MODE_JUMP 3
#define MODE_FALL 4
#define MODE_DYING 5
#define MODE_OVER 6

#define TOP_Y 16     /* the play area starts below the HUD rows 0-1 */
#define BOTTOM_Y 176 /* lowest sprite y (feet on the last screen row) */
#define RIGHT_X 152
#define FALL_LIMIT 24 /* a landing more than this many pixels below the fall's start kills */
#define JUMP_FRAMES 20
#define DYING_FRAMES 48

#define F_SOLID 1
#define F_LADDER 2
#define F_ROPE 4
#define F_FIRE 8
#define F_LASER 16
#define F_ITEM 32
#define F_DOOR 64

/* Registers by constant address: cc65 2.19 -O miscompiled indexed writes through XC_SPR_X[...]
 * (it reused a pointer whose high byte it had not set), so every register write here is a plain
 * absolute store. */
#define REG(addr) (*(volatile unsigned char*)(addr))
#define PLAYER_X REG(0x2040)
#define PLAYER_Y REG(0x2048)
#define PLAYER_TILE REG(0x2050)
#define PLAYER_ATTR REG(0x2058)
#define PLAYER_COLOR REG(0x2060)
#define SKULL_X REG(0x2041)
#define SKULL_Y REG(0x2049)
#define SKULL_TILE REG(0x2051)
#define SKULL_ATTR REG(0x2059)
#define SKULL_COLOR REG(0x2061)
#define BGPAL(v) REG(0x2020 + (v))
#define SPRPAL(v) REG(0x2030 + (v))
#define TILE_STAND 128
#define TILE_WALK 130
#define TILE_CLIMB 132
#define TILE_JUMP 134
#define TILE_SKULL 136

static const signed char jump_dy[JUMP_FRAMES] = {-2, -2, -2, -2, -1, -1, -1, -1, 0, 0,
                                                 0,  0,  1,  1,  1,  1,  2,  2,  2, 2};

static unsigned char tile_flags[128];

static unsigned char joy;
static unsigned char timer;
static unsigned char jump_frame;
static signed char jump_dx;
static signed int fall_top; /* y where the current jump or fall started (room changes shift it) */
static unsigned char rope_cooldown;
static unsigned char facing; /* XC_ATTR_HFLIP when facing left */
static unsigned char anim;
static unsigned char walked; /* 1 if the player walked (or pointed, on a rope) in the last frame */
static unsigned char dying;
static unsigned char skull_active;
static unsigned char skull_y;
static signed char skull_dx;
static unsigned char entry_pending;
static unsigned char respawn_room;
static unsigned char respawn_x;
static unsigned char respawn_y;
static unsigned char respawn_mode;
static unsigned char score_digits[4]; /* the score in hundreds, decimal, most significant first */
static unsigned int rng;
static unsigned char object_taken[OBJECT_COUNT]; /* the bits of `taken`, one byte each */

static unsigned char t; /* scratch: the last probed tile's flags */
static unsigned char i;

#define PROBE(px, py) (XC_PROBE_X = (px), XC_PROBE_Y = (py), XC_PROBE_TILE)
#define FLAGS(px, py) tile_flags[PROBE(px, py) & 127]

static unsigned char random8(void) {
  rng ^= rng << 7;
  rng ^= rng >> 9;
  rng ^= rng << 8;
  return (unsigned char)rng;
}

/* ---- HUD: score (row 0, columns 1-6), lives (row 0, columns 13-17), keys (row 1) -------------- */
static void draw_score(void) {
  XC_MAP[1] = '0' + score_digits[0];
  XC_MAP[2] = '0' + score_digits[1];
  XC_MAP[3] = '0' + score_digits[2];
  XC_MAP[4] = '0' + score_digits[3];
  XC_MAP[5] = '0';
  XC_MAP[6] = '0';
}

static void draw_lives(void) {
  static unsigned char n;
  for (n = 0; n < 5; ++n) XC_MAP[13 + n] = n < lives ? '@' : ' ';
}

static void draw_inventory(void) {
  static unsigned char n;
  static unsigned char* out;
  out = XC_MAP + XC_MAP_STRIDE + 1;
  for (n = 0; n < 9; ++n) out[n] = ' ';
  for (n = inventory & 3; n; --n) *out++ = 'r';
  for (n = (inventory >> 2) & 3; n; --n) *out++ = 'b';
  for (n = (inventory >> 4) & 3; n; --n) *out++ = 'g';
}

static void add_hundreds(unsigned char n) {
  static unsigned char d;
  for (; n; --n) {
    score += 100;
    d = 3;
    for (;;) {
      if (++score_digits[d] != 10) break;
      score_digits[d] = 0;
      if (d == 0) break;
      --d;
    }
  }
  draw_score();
}

/* ---- rooms ------------------------------------------------------------------------------------ */
static unsigned long bit_of(unsigned char index) { return 1UL << index; }

void __fastcall__ copy_room(const char* map); /* copy_room.s */

static void draw_room(void) {
  static unsigned char n;
  static unsigned char* out;
  copy_room(room_map[room]);
  for (n = room_first_object[room]; n < room_first_object[room + 1]; ++n) {
    if (object_taken[n]) continue;
    out = XC_MAP + ((unsigned int)(object_row[n] + 2) << 5) + object_col[n];
    *out = object_tile[n];
    if (tile_flags[object_tile[n]] & F_DOOR) out[XC_MAP_STRIDE] = object_tile[n];
  }
  BGPAL(1) = room_brick[room][0];
  BGPAL(2) = room_brick[room][1];
  BGPAL(3) = room_brick[room][2];
}

static void reset_skull(void) {
  skull_active = skull_floor[room] != 0;
  if (!skull_active) {
    SKULL_ATTR = 0;
    skull_x = 0;
    return;
  }
  skull_y = (unsigned char)(skull_floor[room] << 3);
  skull_x = skull_min[room] + (random8() & 15);
  if (skull_x > skull_max[room]) skull_x = skull_max[room];
  skull_dx = (random8() & 1) ? 1 : -1;
  SKULL_Y = skull_y;
  SKULL_COLOR = XC_RGB(3, 3, 3);
}

static void enter_room(unsigned char next) {
  room = next;
  draw_room();
  reset_skull();
  entry_pending = 1;
}

/* ---- objects ---------------------------------------------------------------------------------- */
/* The object of this room covering map cell (col, row in room rows), or OBJECT_COUNT. */
static unsigned char find_object(unsigned char col, unsigned char row) {
  static unsigned char n;
  for (n = room_first_object[room]; n < room_first_object[room + 1]; ++n) {
    if (object_col[n] != col || object_taken[n]) continue;
    if (object_row[n] == row) return n;
    if ((tile_flags[object_tile[n]] & F_DOOR) && object_row[n] + 1 == row) return n;
  }
  return OBJECT_COUNT;
}

static void remove_object(unsigned char index) {
  static unsigned char* out;
  object_taken[index] = 1;
  taken |= bit_of(index);
  out = XC_MAP + ((unsigned int)(object_row[index] + 2) << 5) + object_col[index];
  *out = ' ';
  if (tile_flags[object_tile[index]] & F_DOOR) out[XC_MAP_STRIDE] = ' ';
}

/* Picks up the key or jewel under pixel (px, py). */
static void pick_up(unsigned char px, unsigned char py) {
  unsigned char index = find_object(px >> 3, (py >> 3) - 2);
  if (index == OBJECT_COUNT) return;
  remove_object(index);
  switch (object_tile[index]) {
    case 'r':
      if ((inventory & 0x03) != 0x03) inventory += 0x01;
      add_hundreds(1);
      break;
    case 'b':
      if ((inventory & 0x0C) != 0x0C) inventory += 0x04;
      add_hundreds(1);
      break;
    case 'g':
      if ((inventory & 0x30) != 0x30) inventory += 0x10;
      add_hundreds(1);
      break;
    default:
      add_hundreds(10);
      break;
  }
  draw_inventory();
}

/* The door tile under pixel (px, py) opens if a key of its colour is carried; 1 if it opened. */
static unsigned char try_door(unsigned char px, unsigned char py) {
  unsigned char door = PROBE(px, py);
  unsigned char mask = door == 'R' ? 0x03 : door == 'B' ? 0x0C : 0x30;
  unsigned char one = door == 'R' ? 0x01 : door == 'B' ? 0x04 : 0x10;
  unsigned char index;
  if ((inventory & mask) == 0) return 0;
  index = find_object(px >> 3, (py >> 3) - 2);
  if (index == OBJECT_COUNT) return 0;
  inventory -= one;
  remove_object(index);
  add_hundreds(3);
  draw_inventory();
  return 1;
}

/* ---- collision helpers ------------------------------------------------------------------------ */
/* 1 if the column at pixel px is blocked anywhere along the player's body (doors open here). */
static unsigned char column_blocked(unsigned char px) {
  static const unsigned char dys[3] = {0, 8, 15};
  static unsigned char n;
  static unsigned char f;
  for (n = 0; n < 3; ++n) {
    f = FLAGS(px, player_y + dys[n]);
    if (f & F_DOOR) {
      if (!try_door(px, player_y + dys[n])) return 1;
    } else if (f & F_SOLID) {
      return 1;
    }
  }
  return 0;
}

/* 1 if the player at (player_x, py) stands on a floor or on a ladder's top cell. */
static unsigned char supported_at(unsigned char py) {
  unsigned char feet = py + 16;
  unsigned char f;
  if (feet >= 192) return 0;
  f = FLAGS(player_x + 1, feet);
  if (f & F_SOLID) return 1;
  if ((f & F_LADDER) && !(FLAGS(player_x + 1, feet - 1) & F_LADDER)) return 1;
  f = FLAGS(player_x + 6, feet);
  if (f & F_SOLID) return 1;
  if ((f & F_LADDER) && !(FLAGS(player_x + 6, feet - 1) & F_LADDER)) return 1;
  return 0;
}

/* Moves one pixel sideways (dx = -1 or 1), leaving the room through an open edge; 0 if blocked. */
static unsigned char step_x(signed char dx) {
  if (dx < 0) {
    if (player_x == 0) {
      if (room_left[room] == NO_ROOM) return 0;
      player_x = RIGHT_X;
      enter_room(room_left[room]);
      return 1;
    }
    if (column_blocked(player_x - 1)) return 0;
    --player_x;
  } else {
    if (player_x == RIGHT_X) {
      if (room_right[room] == NO_ROOM) return 0;
      player_x = 0;
      enter_room(room_right[room]);
      return 1;
    }
    if (column_blocked(player_x + 8)) return 0;
    ++player_x;
  }
  return 1;
}

/* Moves one pixel down, through the bottom edge into the room below; 0 if there is none. */
static unsigned char step_down(void) {
  if (player_y == BOTTOM_Y) {
    if (room_down[room] == NO_ROOM) return 0;
    player_y = TOP_Y;
    fall_top -= BOTTOM_Y - TOP_Y;
    enter_room(room_down[room]);
    return 1;
  }
  ++player_y;
  return 1;
}

/* ---- life and death --------------------------------------------------------------------------- */
static void die(void) {
  --lives;
  draw_lives();
  if (lives == 0) {
    game_over = 1;
    mode = MODE_OVER;
    PLAYER_COLOR = XC_RGB(1, 1, 1);
    return;
  }
  mode = MODE_DYING;
  dying = DYING_FRAMES;
}

static void respawn(void) {
  if (room != respawn_room) {
    room = respawn_room;
    draw_room();
  }
  reset_skull();
  player_x = respawn_x;
  player_y = respawn_y;
  mode = respawn_mode;
  jump_frame = 0;
  rope_cooldown = 0;
  entry_pending = 0;
  PLAYER_COLOR = XC_RGB(3, 3, 3);
}

static void land(void) {
  mode = MODE_GROUND;
  if ((signed int)player_y - fall_top > FALL_LIMIT) die();
}

/* ---- the player's modes ----------------------------------------------------------------------- */
/* The jump goes the way left/right is held; with neither, the way the player walked in the last
 * frame (or, from a rope, faces): so fire alone while running jumps sideways, as a keyboard player
 * (one key at a time) needs. */
static void start_jump(void) {
  mode = MODE_JUMP;
  jump_frame = 0;
  if (joy & XC_JOY_LEFT) {
    jump_dx = -1;
  } else if (joy & XC_JOY_RIGHT) {
    jump_dx = 1;
  } else if (walked) {
    jump_dx = facing ? -1 : 1;
  } else {
    jump_dx = 0;
  }
  fall_top = player_y;
}

static void start_fall(void) {
  mode = MODE_FALL;
  fall_top = player_y;
}

static void update_ground(void) {
  if (!supported_at(player_y)) {
    start_fall();
    return;
  }
  if (joy & XC_JOY_FIRE) {
    start_jump();
    return;
  }
  if ((joy & XC_JOY_UP) && (FLAGS(player_x + 4, player_y + 15) & F_LADDER)) {
    player_x = (player_x + 4) & 0xF8;
    mode = MODE_CLIMB;
    return;
  }
  if ((joy & XC_JOY_DOWN) && (FLAGS(player_x + 4, player_y + 16) & F_LADDER)) {
    player_x = (player_x + 4) & 0xF8;
    mode = MODE_CLIMB;
    return;
  }
  if (joy & (XC_JOY_LEFT | XC_JOY_RIGHT)) {
    facing = (joy & XC_JOY_LEFT) ? XC_ATTR_HFLIP : 0;
    if (step_x((joy & XC_JOY_LEFT) ? -1 : 1)) {
      ++anim;
      walked = 2; /* still set when the next frame's code runs */
    }
    if (!supported_at(player_y)) start_fall();
  }
}

static void update_climb(void) {
  if (joy & XC_JOY_UP) {
    if (FLAGS(player_x + 4, player_y + 15) & F_LADDER) {
      if (player_y == TOP_Y) {
        if (room_up[room] == NO_ROOM) return;
        player_y = BOTTOM_Y;
        enter_room(room_up[room]);
        return;
      }
      --player_y;
      ++anim;
      if (!(FLAGS(player_x + 4, player_y + 15) & F_LADDER) && supported_at(player_y)) mode = MODE_GROUND;
    }
  } else if (joy & XC_JOY_DOWN) {
    if (player_y == BOTTOM_Y) {
      if (FLAGS(player_x + 4, player_y + 15) & F_LADDER) step_down();
      return;
    }
    t = FLAGS(player_x + 4, player_y + 16);
    if (t & F_LADDER) {
      ++player_y;
      ++anim;
    } else if (t & F_SOLID) {
      mode = MODE_GROUND;
    }
  }
}

static void update_rope(void) {
  if (joy & (XC_JOY_LEFT | XC_JOY_RIGHT)) {
    facing = (joy & XC_JOY_LEFT) ? XC_ATTR_HFLIP : 0;
    walked = 2;
  }
  if ((joy & XC_JOY_FIRE) && ((joy & (XC_JOY_LEFT | XC_JOY_RIGHT)) || walked)) {
    start_jump();
    rope_cooldown = 16;
    return;
  }
  if (joy & XC_JOY_UP) {
    if ((FLAGS(player_x + 4, player_y + 3) & F_ROPE) && !(FLAGS(player_x + 4, player_y - 1) & F_SOLID)) {
      --player_y;
      ++anim;
    }
  } else if (joy & XC_JOY_DOWN) {
    if (supported_at(player_y)) {
      mode = MODE_GROUND;
    } else if (FLAGS(player_x + 4, player_y + 5) & F_ROPE) {
      ++player_y;
      ++anim;
    } else {
      start_fall();
      rope_cooldown = 16;
    }
  }
}

static void update_jump(void) {
  signed char dy = jump_dy[jump_frame];
  if (jump_dx != 0 && !step_x(jump_dx)) jump_dx = 0;
  for (; dy < 0; ++dy) {
    if (player_y <= TOP_Y || (FLAGS(player_x + 1, player_y - 1) & F_SOLID) ||
        (FLAGS(player_x + 6, player_y - 1) & F_SOLID)) {
      break;
    }
    --player_y;
  }
  for (; dy > 0; --dy) {
    if (supported_at(player_y)) {
      land();
      return;
    }
    if (!step_down()) break;
  }
  if (rope_cooldown == 0 && (FLAGS(player_x + 4, player_y + 4) & F_ROPE)) {
    player_x = (player_x + 4) & 0xF8;
    mode = MODE_ROPE;
    return;
  }
  if (++jump_frame == JUMP_FRAMES) {
    if (supported_at(player_y)) {
      land();
    } else {
      mode = MODE_FALL;
    }
  }
}

static void update_fall(void) {
  static unsigned char n;
  for (n = 0; n < 2; ++n) {
    if (supported_at(player_y)) {
      land();
      return;
    }
    if (!step_down()) return;
  }
}

/* Fire, lasers and objects under the body; a skull overlapping it. */
static void check_touch(void) {
  static const unsigned char pdx[5] = {2, 5, 2, 5, 4};
  static const unsigned char pdy[5] = {2, 2, 13, 13, 8};
  static unsigned char n;
  static unsigned char f;
  for (n = 0; n < 5; ++n) {
    f = FLAGS(player_x + pdx[n], player_y + pdy[n]);
    if (f & F_FIRE) {
      die();
      return;
    }
    if ((f & F_LASER) && laser_on) {
      die();
      return;
    }
    if (f & F_ITEM) pick_up(player_x + pdx[n], player_y + pdy[n]);
  }
  if (skull_active && (unsigned char)(player_x - skull_x + 5) < 11 && player_y + 15 >= skull_y + 8 &&
      player_y <= skull_y + 15) {
    die();
  }
}

static void update_skull(void) {
  if (!skull_active) return;
  skull_x += skull_dx;
  if (skull_x <= skull_min[room]) skull_dx = 1;
  if (skull_x >= skull_max[room]) skull_dx = -1;
  SKULL_X = skull_x;
  SKULL_TILE = (skull_x & 4) ? TILE_SKULL + 2 : TILE_SKULL;
  SKULL_ATTR = XC_ATTR_VISIBLE | (skull_dx < 0 ? XC_ATTR_HFLIP : 0);
}

static void update_lasers(void) {
  unsigned char on = (timer & 0x40) == 0;
  if (on == laser_on) return;
  laser_on = on;
  BGPAL(8) = on ? XC_RGB(3, 0, 3) : XC_RGB(0, 0, 0);
}

static void draw_player(void) {
  unsigned char tile = TILE_STAND;
  if (mode == MODE_CLIMB || mode == MODE_ROPE) {
    tile = TILE_CLIMB;
    PLAYER_ATTR = XC_ATTR_VISIBLE | ((anim & 8) ? XC_ATTR_HFLIP : 0);
  } else {
    if (mode == MODE_JUMP || mode == MODE_FALL) {
      tile = TILE_JUMP;
    } else if (anim & 4) {
      tile = TILE_WALK;
    }
    PLAYER_ATTR = XC_ATTR_VISIBLE | facing;
  }
  if (mode == MODE_DYING) PLAYER_ATTR = (dying & 4) ? XC_ATTR_VISIBLE | XC_ATTR_VFLIP : 0;
  PLAYER_TILE = tile;
  PLAYER_X = player_x;
  PLAYER_Y = player_y;
}

/* ---- start-up --------------------------------------------------------------------------------- */
static void setup(void) {
  static const unsigned char bg_colors[16] = {
      XC_RGB(0, 0, 0), XC_RGB(2, 1, 0), XC_RGB(1, 0, 0), XC_RGB(3, 2, 1), XC_RGB(3, 2, 0), XC_RGB(3, 3, 1),
      XC_RGB(3, 1, 0), XC_RGB(3, 3, 0), XC_RGB(3, 0, 3), XC_RGB(3, 3, 3), XC_RGB(3, 0, 0), XC_RGB(0, 1, 3),
      XC_RGB(0, 3, 0), XC_RGB(0, 3, 3), XC_RGB(1, 1, 1), XC_RGB(2, 2, 2)};
  for (i = 0; i < 16; ++i) REG(0x2020 + i) = bg_colors[i];
  SPRPAL(2) = XC_RGB(3, 2, 1); /* skin */
  SPRPAL(3) = XC_RGB(2, 1, 0); /* hat */
  SPRPAL(4) = XC_RGB(0, 1, 2); /* trousers */
  SPRPAL(5) = XC_RGB(1, 0, 0); /* skull eyes */
  XC_MAPBASE = XC_MAP_PAGE;
  XC_TILEBASE = (unsigned char)((unsigned int)tiles >> 8);
  XC_SPRBASE = (unsigned char)((unsigned int)tiles >> 8);

  tile_flags['#'] = F_SOLID;
  tile_flags['='] = F_SOLID;
  tile_flags['H'] = F_LADDER;
  tile_flags['|'] = F_ROPE;
  tile_flags['^'] = F_FIRE;
  tile_flags['!'] = F_LASER;
  tile_flags['r'] = F_ITEM;
  tile_flags['b'] = F_ITEM;
  tile_flags['g'] = F_ITEM;
  tile_flags['$'] = F_ITEM;
  tile_flags['R'] = F_SOLID | F_DOOR;
  tile_flags['B'] = F_SOLID | F_DOOR;
  tile_flags['G'] = F_SOLID | F_DOOR;

  rng = REG(0x2004) | ((unsigned int)REG(0x2005) << 8);
  rng ^= REG(0x2006) | ((unsigned int)REG(0x2007) << 8);
  if (rng == 0) rng = 0xACE1u;
  timer = random8();
  laser_on = 2; /* forces the first palette write */
  update_lasers();

  /* The HUD rows start as tile 0 (blank, like ' '): only the score and the lives need drawing. */
  lives = 5;
  draw_score();
  draw_lives();

  player_x = 56;
  player_y = 48;
  mode = MODE_GROUND;
  respawn_room = 1;
  respawn_x = player_x;
  respawn_y = player_y;
  respawn_mode = MODE_GROUND;
  PLAYER_COLOR = XC_RGB(3, 3, 3);
  enter_room(1);
  entry_pending = 0;
  draw_player();
}

void main(void) {
  setup();
  xc_wait_frame();
  for (;;) {
    joy = XC_JOY;
    ++timer;
    update_lasers();
    if (mode == MODE_OVER) {
      xc_wait_frame();
      continue;
    }
    if (warp != 0 && warp <= ROOM_COUNT && mode < MODE_DYING) {
      player_x = room_spawn_x[warp - 1];
      player_y = room_spawn_y[warp - 1];
      mode = MODE_GROUND;
      enter_room(warp - 1);
      warp = 0;
    }
    if (mode == MODE_DYING) {
      if (--dying == 0) respawn();
    } else {
      if (rope_cooldown) --rope_cooldown;
      if (walked) --walked;
      update_skull();
      switch (mode) {
        case MODE_GROUND:
          update_ground();
          break;
        case MODE_CLIMB:
          update_climb();
          break;
        case MODE_ROPE:
          update_rope();
          break;
        case MODE_JUMP:
          update_jump();
          break;
        default:
          update_fall();
          break;
      }
      if (mode < MODE_DYING) check_touch();
      if (entry_pending && mode <= MODE_ROPE) {
        entry_pending = 0;
        respawn_room = room;
        respawn_x = player_x;
        respawn_y = player_y;
        respawn_mode = mode;
      }
    }
    draw_player();
    xc_wait_frame();
  }
}
