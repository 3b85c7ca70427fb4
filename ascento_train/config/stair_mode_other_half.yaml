# Overlaid last on v10's configuration (the seven overlays + stairs_anneal.yaml), resumed from
# ascento_stairs_v10's checkpoint (9600). v10 drives the other terrains in 95.5 % with stair
# mode off and only 80.2 % with it on (2000 trials; 14 % of the trials stop upright 20-60 cm
# short): stair mode was on in 20 % of the non-stairs episodes (stairs_focus.yaml), so that
# command was trained on ~10 % of all envs against ~43 % on the stairs columns. A person will
# leave the toggle on over flat ground. Half of the non-stairs episodes with stair mode on.
task:
  stair_mode_on_other_terrains_fraction: 0.5
