# sprawl-sim figure 'battery' of study 'battery_paper_damping' (results: out/pd_battery/results.json)
# Written by `sprawl plot`; restyle by editing this file and running `gnuplot <this file>` in its folder.
# The data below is also in battery.png.dat (plain tables, one gnuplot index per block).
set encoding utf8
if (strstrt(GPVAL_TERMINALS, 'pngcairo') > 0) {
  set terminal pngcairo size 1000,706 noenhanced font 'Sans,12' linewidth 1.3 background rgb 'white'
} else {
  set terminal png size 1000,706 noenhanced font 'Sans,12' linewidth 1.3 background rgb 'white'
}
set output "battery.png"

# design points whose ok runs are not all period-1
# columns: x mean_speed
$not_period1 << EOD
-0.03 0.5542130526
0 0.5258343999
0.03 0.5294711446
-0.1 0.3613734421
-0.06 0.4299041898
-0.1 0.228317015
-0.06 0.3180605794
-0.03 0.414949023
EOD

# mean over the ok runs of each design point for battery.mass = 0.02 kg
# columns: battery.x[m] mean_speed min_speed max_speed ok_runs runs all_period1(1/0/-1)
$series0 << EOD
-0.1 0.5191137904 0.5191100345 0.5191212998 3 3 1
-0.06 0.5411779403 0.5411768991 0.5411799704 3 3 1
-0.03 0.5542130526 0.5540364268 0.5544683484 3 3 0
0 0.5258343999 0.5258144369 0.5258507924 3 3 0
0.03 0.5294711446 0.5294425524 0.5295283067 3 3 0
EOD

# mean over the ok runs of each design point for battery.mass = 0.06 kg
# columns: battery.x[m] mean_speed min_speed max_speed ok_runs runs all_period1(1/0/-1)
$series1 << EOD
-0.1 0.3613734421 0.359343445 0.3624670631 3 3 0
-0.06 0.4299041898 0.4298145141 0.4300262571 3 3 0
-0.03 0.4820087881 0.48200876 0.4820088164 3 3 1
0 0.5277628554 0.527747974 0.5277703095 3 3 1
EOD

# mean over the ok runs of each design point for battery.mass = 0.1 kg
# columns: battery.x[m] mean_speed min_speed max_speed ok_runs runs all_period1(1/0/-1)
$series2 << EOD
-0.1 0.228317015 0.2280485057 0.228842343 3 3 0
-0.06 0.3180605794 0.3174862246 0.3185837991 3 3 0
-0.03 0.414949023 0.4144171122 0.4154120234 3 3 0
EOD

# runs with status 'unstable', at their speed (0 if none was recorded)
# columns: x speed_shown speed_recorded series
$unstable << EOD
0.03 0.03326679219 0.03326679219 1 # unstable
0.03 0.02669636611 0.02669636611 2 # unstable
0 0.04518191031 0.04518191031 2 # unstable
0.03 0.03315660483 0.03315660483 1 # unstable
0.03 0.02680915708 0.02680915708 2 # unstable
0 0.04518190419 0.04518190419 2 # unstable
0.03 0.03330724297 0.03330724297 1 # unstable
0.03 0.02655413399 0.02655413399 2 # unstable
0 0.04518190641 0.04518190641 2 # unstable
EOD

# the design point with the highest mean speed over its ok runs
# columns: x mean_speed
$maximum << EOD
-0.03 0.5542130526
EOD

set title "Battery mass x position: speed - study 'battery_paper_damping' (45 runs, 9 not ok)\nup to 3 runs per point; line: mean of the ok runs, bars: their min to max"
set xlabel "battery position [m]   (battery.x, + forward of the body COM)"
set ylabel "speed [m/s]"
set grid lc rgb '#dddddd' lw 1
set offsets graph 0.04, graph 0.04, graph 0.08, graph 0.08
set xzeroaxis lt -1 lc rgb '#999999'
set arrow 1 from 0, graph 0 to 0, graph 1 nohead dt 2 lw 1.5 lc rgb '#888888'
set label 1 'body COM' at first 0, graph 0.97 offset 0.6,0 left tc rgb '#666666'
set label 2 "max 0.554 m/s at -0.03 m\nbattery.mass = 0.02 kg" at first -0.03, first 0.5542130526 offset 2.2,1.4 left front font ',12'
set key at screen 0.5, screen 0.015 center bottom horizontal maxcols 2 box opaque spacing 1.2 width 2
set bmargin 8.75
plot $series0 using 1:2:3:4 with yerrorlines lw 2 pt 7 ps 1.2 lc rgb '#1f77b4' title "battery.mass = 0.02 kg", \
     $series1 using 1:2:3:4 with yerrorlines lw 2 pt 7 ps 1.2 lc rgb '#d62728' title "battery.mass = 0.06 kg", \
     $series2 using 1:2:3:4 with yerrorlines lw 2 pt 7 ps 1.2 lc rgb '#2ca02c' title "battery.mass = 0.1 kg", \
     $not_period1 using 1:2 with points pt 12 ps 2.4 lw 1.5 lc rgb '#444444' title 'not period-1', \
     $unstable using 1:2 with points pt 2 ps 1.8 lw 2.5 lc rgb '#d62728' title 'unstable run (0: no speed)', \
     $maximum using 1:2 with points pt 6 ps 3.5 lw 2.5 lc rgb '#000000' title 'maximum'
unset output
