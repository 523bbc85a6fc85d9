#!/usr/bin/env python3
"""Checks the room maps of ../rooms.h (CC0): sizes, tiles, ladders, and that every open side edge
and every ladder leaving through the top or bottom edge lines up with its neighbour.
Run: python3 check_rooms.py  (exit status 1 and a message per problem)."""
import os
import re
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
text = open(os.path.join(HERE, "..", "rooms.h")).read()

def array(name):
    body = re.search(r"%s\[[^\]]*\](?:\[[^\]]*\])?\s*=\s*\{(.*?)\};" % name, text, re.S).group(1)
    return body

maps_body = array("room_maps")
rows = re.findall(r'"([^"\n]*)"', re.sub(r"/\*.*?\*/", "", maps_body, flags=re.S))
count = int(re.search(r"#define ROOM_COUNT (\d+)", text).group(1))
problems = []
if len(rows) != 22 * count:
    problems.append("expected %d rows, found %d" % (22 * count, len(rows)))
rooms = [rows[22 * r:22 * r + 22] for r in range(count)]

def nums(name):
    return [int(v) if v.strip() != "NO_ROOM" else None for v in array(name).split(",") if v.strip()]

left, right, up, down = nums("room_left"), nums("room_right"), nums("room_up"), nums("room_down")
ALLOWED = set(" #=H|^![")
for r, room in enumerate(rooms):
    for y, row in enumerate(room):
        if len(row) != 20:
            problems.append("room %d row %d: %d characters" % (r, y, len(row)))
        for ch in row:
            if ch not in ALLOWED:
                problems.append("room %d row %d: tile %r" % (r, y, ch))
    # Ladders: unbroken columns whose top cell is a floor-row cell (air above unless at the top edge).
    for c in range(20):
        for y in range(22):
            if room[y][c] != "H":
                continue
            if y == 0 or room[y - 1][c] != "H":  # top of a ladder
                if y == 0:
                    if up[r] is None or rooms[up[r]][21][c] != "H":
                        problems.append("room %d col %d: ladder leaves the top without a ladder above" % (r, c))
                elif room[y - 1][c] not in " ":
                    problems.append("room %d col %d row %d: ladder top under %r" % (r, c, y, room[y - 1][c]))
            if y == 21 or room[y + 1][c] != "H":  # bottom of a ladder
                if y == 21:
                    if down[r] is None or rooms[down[r]][0][c] != "H":
                        problems.append("room %d col %d: ladder leaves the bottom without a ladder below" % (r, c))
                elif room[y + 1][c] not in "#=":
                    problems.append("room %d col %d row %d: ladder bottom on %r" % (r, c, y, room[y + 1][c]))
    for y in range(22):
        if room[y][0] != "#" and room[y][0] != "=" and left[r] is None:
            problems.append("room %d row %d: open left edge without a neighbour" % (r, y))
        if room[y][19] not in "#=" and right[r] is None:
            problems.append("room %d row %d: open right edge without a neighbour" % (r, y))
        if left[r] is not None and (room[y][0] in "#=") != (rooms[left[r]][y][19] in "#="):
            problems.append("room %d row %d: left edge differs from room %d" % (r, y, left[r]))
    for c in range(20):
        if down[r] is not None and (room[21][c] == " ") != (rooms[down[r]][0][c] == " "):
            problems.append("room %d col %d: bottom edge differs from room %d" % (r, c, down[r]))
    for name, table, back in (("left", left, right), ("right", right, left), ("up", up, down), ("down", down, up)):
        if table[r] is not None and back[table[r]] != r:
            problems.append("room %d: %s neighbour %d does not lead back" % (r, name, table[r]))
for p in problems:
    print(p)
print("%d rooms, %d problems" % (count, len(problems)))
sys.exit(1 if problems else 0)
