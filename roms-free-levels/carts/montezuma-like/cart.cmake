# The montezuma-like cartridge (docs/montezuma-like.md): a pyramid of rooms, CC0.
xacktr_add_cart(montezuma-like
  SOURCES carts/montezuma-like/main.c carts/montezuma-like/copy_room.s
  PACK_ARGS --title "montezuma-like" --hud 0:16 --max-frames 27000
            --info room=room:1 --info x=player_x:1 --info y=player_y:1 --info inventory=inventory:1
            --info lives=lives:1:lives --info score=score:2:score --info game_over=game_over:1:game_over
            --info mode=mode:1 --info skull_x=skull_x:1 --info laser_on=laser_on:1 --info taken=taken:4
            --info warp=warp:1)
