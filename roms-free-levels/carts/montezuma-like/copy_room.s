; copy_room: copies a room map (22 rows of 20 tile bytes, rows packed) from ROM into the tile map
; rows 2..23 at $0240 (stride 32). About 7,500 cycles; the C loop with memcpy took 16,000, which
; did not fit the boot frame. CC0 (roms-free-levels/LICENSE).
;
;   void __fastcall__ copy_room(const char* map);

        .export         _copy_room
        .importzp       ptr1, ptr2

ROOM_DEST       = $0240                 ; XC_MAP + 2 * 32

.segment        "CODE"

_copy_room:
        sta     ptr1
        stx     ptr1+1
        lda     #<ROOM_DEST
        sta     ptr2
        lda     #>ROOM_DEST
        sta     ptr2+1
        ldx     #22
@row:   ldy     #19
@cell:  lda     (ptr1),y
        sta     (ptr2),y
        dey
        bpl     @cell
        clc
        lda     ptr1
        adc     #20
        sta     ptr1
        bcc     @src_done
        inc     ptr1+1
@src_done:
        clc
        lda     ptr2
        adc     #32
        sta     ptr2
        bcc     @dst_done
        inc     ptr2+1
@dst_done:
        dex
        bne     @row
        rts
