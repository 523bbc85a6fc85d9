/* The pyramid of the montezuma-like cart (CC0, roms-free-levels/LICENSE): room maps, neighbours,
 * objects and skulls. docs/montezuma-like.md draws the map.
 *
 * A room is 22 rows of 20 characters, the screen's tile rows 2..23 (rows 0-1 are the HUD); each
 * character is the tile index itself (tiles.h): '#' '=' wall/floor, 'H' ladder, '|' rope,
 * '^' fire, '!' laser beam (deadly while the gates are on), '[' laser emitter, ' ' air. A player
 * standing on a floor in row r has y = 8 * r. Keys, doors and jewels are objects (below), drawn
 * on top of the room while not taken. Rules the maps keep (tools/check_rooms.py checks them):
 * a ladder is one unbroken column whose top cell sits in a floor row and whose bottom rests on a
 * floor or leaves through the bottom edge into the same column of the room below; an opening in
 * a side edge lines up with the neighbour's opening. */
#ifndef MONTEZUMA_LIKE_ROOMS_H
#define MONTEZUMA_LIKE_ROOMS_H

#define ROOM_COUNT 12
#define NO_ROOM 0xFF

static const char room_maps[ROOM_COUNT][22 * 20 + 1] = {
    /* 0: top left, the laser hall. In from the right; down the long ladder; a rope to the jewel
     * ledge; the blue key by the exit ladder (a skull rolls there). */
    "####################"
    "#     [  [         #"
    "#     !  !         #"
    "#     !  !         #"
    "#     !  !          "
    "#     !  !          "
    "#===H==============="
    "#   H              #"
    "#   H              #"
    "#   H              #"
    "#   H              #"
    "#   H     =        #"
    "#   H     |        #"
    "#   H     |        #"
    "#   H     |        #"
    "#   H     | ####   #"
    "#   H     |        #"
    "#   H     |        #"
    "#   H     |        #"
    "#   H              #"
    "#===============H==#"
    "################H###",
    /* 1: top middle, the start. Red doors left and right; the key at the lower right needs the
     * ladder, a jump to the rope, a drop, a ladder, a jump over the skull and a climb. */
    "####################"
    "#                  #"
    "#                  #"
    "#                  #"
    "                    "
    "                    "
    "####  ####H###  ####"
    "#     |   H        #"
    "#     |   H        #"
    "#     |   H        #"
    "#     |   H        #"
    "#     | ######     #"
    "#     |            #"
    "#                  #"
    "#                  #"
    "###H####    ####H###"
    "#  H            H  #"
    "#  H            H  #"
    "#  H            H  #"
    "#  H            H  #"
    "##########H#########"
    "##########H#########",
    /* 2: top right, the green key on a pedestal past a gap and a skull; a jewel between fires. */
    "####################"
    "#                  #"
    "#                  #"
    "#                  #"
    "                   #"
    "                   #"
    "####H#########  ####"
    "#   H              #"
    "#   H              #"
    "#   H              #"
    "#   H              #"
    "#   H              #"
    "#   H              #"
    "#   H              #"
    "#   H              #"
    "#   H              #"
    "#   H              #"
    "#   H              #"
    "#   H              #"
    "#   H   ^    ^     #"
    "################H###"
    "################H###",
    /* 3: far left, a dead end: a jewel by a fire under a skull's floor, one behind a laser gate
     * at the top of a long ladder. */
    "####################"
    "#                  #"
    "#                  #"
    "#                  #"
    "#                  #"
    "#       [          #"
    "#       !          #"
    "#       !          #"
    "############H#     #"
    "#           H      #"
    "#           H      #"
    "#           H      #"
    "#           H      #"
    "#           H      #"
    "#           H      #"
    "#           H      #"
    "#           H      #"
    "#           H      #"
    "#           H       "
    "#     ^     H       "
    "####################"
    "####################",
    /* 4: below the laser hall. Fires and a skull guard the way left; a ladder to a jewel ledge. */
    "################H###"
    "#               H  #"
    "#               H  #"
    "#               H  #"
    "#               H  #"
    "#               H  #"
    "#               H  #"
    "#               H  #"
    "#               H  #"
    "#               H  #"
    "###H##          H  #"
    "#  H            H  #"
    "#  H            H  #"
    "#  H            H  #"
    "#  H            H  #"
    "#  H            H  #"
    "#  H            H  #"
    "#  H            H  #"
    "   H            H   "
    "   H   ^    ^   H   "
    "####################"
    "####################",
    /* 5: below the start. A red key past a fire, a jewel behind a blue door, the way down. */
    "##########H#########"
    "#         H        #"
    "#         H        #"
    "#         H        #"
    "#         H        #"
    "#         H        #"
    "#         H        #"
    "#         H        #"
    "#         H        #"
    "#         H        #"
    "#     ^   H        #"
    "#######H############"
    "#      H           #"
    "#      H           #"
    "#      H           #"
    "#      H           #"
    "#      H           #"
    "#      H           #"
    "       H            "
    "       H            "
    "##########H#########"
    "##########H#########",
    /* 6: below the green key room. Two laser gates on the floor; a rope to a jewel ledge. */
    "################H###"
    "#               H  #"
    "#               H  #"
    "#               H  #"
    "#               H  #"
    "#               H  #"
    "#               H  #"
    "#               H  #"
    "#       =       H  #"
    "#       |       H  #"
    "#       |       H  #"
    "#       | ###   H  #"
    "#       |       H  #"
    "#       |       H  #"
    "#       |       H  #"
    "#       |       H  #"
    "#       |       H  #"
    "#    [  |    [  H  #"
    "     !       !  H   "
    "     !       !  H   "
    "####################"
    "####################",
    /* 7: far right, the treasury: two jewels behind the green door, above a skull and a fire. */
    "####################"
    "#                  #"
    "#                  #"
    "#                  #"
    "#                  #"
    "#                  #"
    "#                  #"
    "#                  #"
    "#                  #"
    "#           ^      #"
    "###############H####"
    "#              H   #"
    "#              H   #"
    "#              H   #"
    "#              H   #"
    "#              H   #"
    "#              H   #"
    "#              H   #"
    "               H   #"
    "               H   #"
    "###H################"
    "###H################",
    /* 8: the crypt below the start: ropes down from a bridge to two jewels between laser gates. */
    "##########H#########"
    "#         H        #"
    "#         H        #"
    "#         H        #"
    "#         H        #"
    "#         H        #"
    "#         H        #"
    "#         H        #"
    "# |       H      | #"
    "# |       H      | #"
    "# |       H      | #"
    "# |       H      | #"
    "# | ############ | #"
    "# |              | #"
    "# |              | #"
    "# |              | #"
    "# |              | #"
    "# |     [  [     | #"
    "        !  !        "
    "        !  !        "
    "####################"
    "####################",
    /* 9: bottom left, the red key on a ledge up a ladder, past two fires and a skull. */
    "####################"
    "#                  #"
    "#                  #"
    "#                  #"
    "#                  #"
    "#                  #"
    "#                  #"
    "#####H             #"
    "#    H             #"
    "#    H             #"
    "#    H             #"
    "#    H             #"
    "#    H             #"
    "#    H             #"
    "#    H             #"
    "#    H             #"
    "#    H             #"
    "#    H             #"
    "#    H              "
    "#    H   ^    ^     "
    "####################"
    "####################",
    /* 10: bottom, a laser gate, a jewel up a ladder, a fire and a red door on the way east. */
    "####################"
    "#                  #"
    "#                  #"
    "#                  #"
    "#                  #"
    "#                  #"
    "#                  #"
    "#                  #"
    "#                  #"
    "#                  #"
    "#                  #"
    "#######H           #"
    "#      H           #"
    "#      H           #"
    "#      H           #"
    "#      H           #"
    "#      H           #"
    "#  [   H           #"
    "   !   H            "
    "   !   H   ^        "
    "####################"
    "####################",
    /* 11: bottom right, the vault: two jewels past laser gates and a skull; a ladder up to 7. */
    "###H################"
    "#  H               #"
    "#  H               #"
    "#  H               #"
    "#  H               #"
    "#  H               #"
    "#  H               #"
    "#  H               #"
    "#  H               #"
    "#  H               #"
    "#  H               #"
    "#  H               #"
    "#  H               #"
    "#  H               #"
    "#  H               #"
    "#  H               #"
    "#  H               #"
    "#  H   [  [        #"
    "   H   !  !        #"
    "   H   !  !        #"
    "####################"
    "####################",
};

static const char* const room_map[ROOM_COUNT] = {room_maps[0], room_maps[1], room_maps[2],
                                                  room_maps[3], room_maps[4], room_maps[5],
                                                  room_maps[6], room_maps[7], room_maps[8],
                                                  room_maps[9], room_maps[10], room_maps[11]};

/* Neighbours through the left, right, top and bottom edges (NO_ROOM: the edge is a wall). */
static const unsigned char room_left[ROOM_COUNT] = {NO_ROOM, 0, 1, NO_ROOM, 3, 4, 5, 6, 9, NO_ROOM, 8, 10};
static const unsigned char room_right[ROOM_COUNT] = {1, 2, NO_ROOM, 4, 5, 6, 7, NO_ROOM, 10, 8, 11, NO_ROOM};
static const unsigned char room_up[ROOM_COUNT] = {NO_ROOM, NO_ROOM, NO_ROOM, NO_ROOM, 0,       1,
                                                 2,       NO_ROOM, 5,       NO_ROOM, NO_ROOM, 7};
static const unsigned char room_down[ROOM_COUNT] = {4, 5, 6, NO_ROOM, NO_ROOM, 8, NO_ROOM, 11, NO_ROOM, NO_ROOM, NO_ROOM, NO_ROOM};

/* Where a test's warp (the `warp` RAM hook) puts the player: a floor by each room's entrance. */
static const unsigned char room_spawn_x[ROOM_COUNT] = {152, 56, 0, 152, 128, 80, 128, 0, 80, 152, 0, 24};
static const unsigned char room_spawn_y[ROOM_COUNT] = {48, 48, 48, 160, 160, 88, 160, 160, 96, 160, 160, 160};

/* Brick colours of each room (palette values 1 brick, 2 mortar, 3 light): XC_RGB levels. */
static const unsigned char room_brick[ROOM_COUNT][3] = {
    {XC_RGB(2, 1, 0), XC_RGB(1, 0, 0), XC_RGB(3, 2, 1)}, {XC_RGB(2, 1, 0), XC_RGB(1, 0, 0), XC_RGB(3, 2, 1)},
    {XC_RGB(2, 1, 0), XC_RGB(1, 0, 0), XC_RGB(3, 2, 1)}, {XC_RGB(1, 1, 2), XC_RGB(0, 0, 1), XC_RGB(2, 2, 3)},
    {XC_RGB(1, 1, 2), XC_RGB(0, 0, 1), XC_RGB(2, 2, 3)}, {XC_RGB(1, 1, 2), XC_RGB(0, 0, 1), XC_RGB(2, 2, 3)},
    {XC_RGB(1, 1, 2), XC_RGB(0, 0, 1), XC_RGB(2, 2, 3)}, {XC_RGB(1, 1, 2), XC_RGB(0, 0, 1), XC_RGB(2, 2, 3)},
    {XC_RGB(1, 2, 1), XC_RGB(0, 1, 0), XC_RGB(2, 3, 2)}, {XC_RGB(1, 2, 1), XC_RGB(0, 1, 0), XC_RGB(2, 3, 2)},
    {XC_RGB(1, 2, 1), XC_RGB(0, 1, 0), XC_RGB(2, 3, 2)}, {XC_RGB(1, 2, 1), XC_RGB(0, 1, 0), XC_RGB(2, 3, 2)},
};

/* Objects, sorted by room: tile (key 'r' 'b' 'g', door 'R' 'B' 'G' two cells tall, jewel '$'),
 * column and room row (screen row - 2; a door's top cell). Object i is taken when bit i of the
 * info value `taken` is set. */
#define OBJECT_COUNT 24
/* Objects of room r: indices room_first_object[r] .. room_first_object[r + 1] - 1. */
static const unsigned char room_first_object[ROOM_COUNT + 1] = {0, 2, 5, 7, 9, 10, 13, 14, 17, 19, 20, 22, 24};
static const unsigned char object_tile[OBJECT_COUNT] = {'$', 'b', 'r', 'R', 'R', 'g', '$', '$', '$', '$', 'r', 'B', '$', '$', '$', '$', 'G', '$', '$', 'r', '$', 'R', '$', '$'};
static const unsigned char object_col[OBJECT_COUNT] = {14, 15, 18, 2, 17, 17, 10, 2, 3, 2, 3, 14, 16, 11, 2, 4, 8, 9, 10, 2, 4, 14, 14, 16};
static const unsigned char object_row[OBJECT_COUNT] = {14, 19, 14, 4, 4, 5, 19, 7, 19, 9, 10, 9, 10, 10, 9, 9, 8, 19, 19, 6, 10, 18, 19, 19};

/* One rolling skull per room at most: the floor row it rolls on (0: none) and its x range. */
static const unsigned char skull_floor[ROOM_COUNT] = {20, 20, 6, 20, 20, 20, 0, 20, 0, 20, 0, 20};
static const unsigned char skull_min[ROOM_COUNT] = {48, 36, 48, 64, 64, 84, 0, 40, 0, 80, 0, 96};
static const unsigned char skull_max[ROOM_COUNT] = {112, 116, 100, 140, 88, 140, 0, 108, 0, 104, 0, 140};

#endif
