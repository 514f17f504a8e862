# sprawl-sim figure 'stride_period' of study 'stride_period' (results: out/stride_period/results.json)
# Written by `sprawl plot`; restyle by editing this file and running `gnuplot <this file>` in its folder.
# The data below is also in stride_period.png.dat (plain tables, one gnuplot index per block).
set encoding utf8
if (strstrt(GPVAL_TERMINALS, 'pngcairo') > 0) {
  set terminal pngcairo size 1000,684 noenhanced font 'Sans,12' linewidth 1.3 background rgb 'white'
} else {
  set terminal png size 1000,684 noenhanced font 'Sans,12' linewidth 1.3 background rgb 'white'
}
set output "stride_period.png"

# design points whose ok runs are not all period-1
# columns: x mean_speed
$not_period1 << EOD
90 0.4669023147
100 0.4879825394
150 0.532573993
160 0.5017174122
170 0.4530377358
180 0.4384885459
EOD

# mean over the ok runs of each design point
# columns: gait.stride_period[ms] mean_speed min_speed max_speed ok_runs runs all_period1(1/0/-1)
$series0 << EOD
90 0.4669023147 0.4669021698 0.4669026017 3 3 0
100 0.4879825394 0.4879816345 0.4879842649 3 3 0
110 0.5048917238 0.5048917235 0.5048917241 3 3 1
120 0.5205415728 0.5205406319 0.5205434544 3 3 1
130 0.532689448 0.5326643853 0.5327392364 3 3 1
140 0.5325140872 0.5295417005 0.5340169855 3 3 1
150 0.532573993 0.5325081867 0.5326614289 3 3 0
160 0.5017174122 0.5014382548 0.5019818015 3 3 0
170 0.4530377358 0.4447934686 0.4612820031 2 3 0
180 0.4384885459 0.4384885459 0.4384885459 1 3 0
EOD

# runs with status 'unstable', at their speed (0 if none was recorded)
# columns: x speed_shown speed_recorded series
$unstable << EOD
80 0.06713076012 0.06713076012 0 # unstable
180 0.02484968962 0.02484968962 0 # unstable
190 0.02314020957 0.02314020957 0 # unstable
200 0.02170910496 0.02170910496 0 # unstable
80 0.06715797639 0.06715797639 0 # unstable
190 0.0231402099 0.0231402099 0 # unstable
200 0.02170910425 0.02170910425 0 # unstable
80 0.06714825669 0.06714825669 0 # unstable
170 0.3448442162 0.3448442162 0 # unstable
180 0.02471861327 0.02471861327 0 # unstable
190 0.02314021008 0.02314021008 0 # unstable
200 0.02170910492 0.02170910492 0 # unstable
EOD

# the design point with the highest mean speed over its ok runs
# columns: x mean_speed
$maximum << EOD
130 0.532689448
EOD

set title "Fig. 4: speed vs stride period - study 'stride_period' (39 runs, 12 not ok)\nup to 3 runs per point; line: mean of the ok runs, bars: their min to max"
set xlabel "stride period [ms]   (gait.stride_period)"
set ylabel "speed [m/s]"
set grid lc rgb '#dddddd' lw 1
set offsets graph 0.04, graph 0.04, graph 0.08, graph 0.08
set xzeroaxis lt -1 lc rgb '#999999'
set label 2 "max 0.533 m/s at 130 ms" at first 130, first 0.532689448 offset 2.2,1.4 left front font ',12'
set key at screen 0.5, screen 0.015 center bottom horizontal maxcols 2 box opaque spacing 1.2 width 2
set bmargin 7.5
plot $series0 using 1:2:3:4 with yerrorlines lw 2 pt 7 ps 1.2 lc rgb '#1f77b4' title "mean speed, ok runs", \
     $not_period1 using 1:2 with points pt 12 ps 2.4 lw 1.5 lc rgb '#444444' title 'not period-1', \
     $unstable using 1:2 with points pt 2 ps 1.8 lw 2.5 lc rgb '#d62728' title 'unstable run (0: no speed)', \
     $maximum using 1:2 with points pt 6 ps 3.5 lw 2.5 lc rgb '#000000' title 'maximum'
unset output
