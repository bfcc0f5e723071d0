# Sourced by scripts/train-default.sh and scripts/reproduce.sh: sizes read off
# a PreWorld config file (model/configs/*.yaml).
#   config_resolution CONFIG   -> WxH, the camera images (image_width x image_height)
#   config_output_grid CONFIG  -> NXxNYxNZ, the output grid: output's, or the
#                                 volume's where output sets none (model/config.h OutputConfig)
config_resolution() {
  awk '/^image_width:/{w=$2} /^image_height:/{h=$2} END{print w "x" h}' "$1"
}
config_output_grid() {
  awk '/^[a-z0-9_]+:/{sec=$1} {k=sec $1} k=="volume:nx:"{vx=$2} k=="volume:ny:"{vy=$2} k=="volume:nz:"{vz=$2}
       k=="output:nx:"{ox=$2} k=="output:ny:"{oy=$2} k=="output:nz:"{oz=$2}
       END{if (ox > 0) print ox "x" oy "x" oz; else print vx "x" vy "x" vz}' "$1"
}
