# needle neighbourhood figure, written by bench/needle_map.py; run `gnuplot needle_neighbourhood.png.gp` in its folder
set terminal pngcairo size 1560,1350 noenhanced font 'Sans,11' background rgb 'white'
set output 'needle_neighbourhood.png'
set multiplot layout 3,3 title "Fine map around the v3 grid's best (K 0.075, (0.06, 0.20) m, 0.4582 m/s): study needle_neighbourhood, 729 runs\ngrey x: nose dive, black +: other failure, open circle: ok but not period-1, filled square: feasible (status ok, residual <= 0.05), colour = speed; star: feasible and at least as fast as 0.4582 m/s" font ',12'
set xrange [0.0475:0.0725]
set yrange [0.15:0.25]
set cbrange [0.38:0.48]
set palette defined (0 '#2c7bb6', 0.5 '#ffffbf', 1 '#d7191c')
set xlabel 'intersection x [m]'
set ylabel 'intersection z [m]'
set xtics 0.005
set ytics 0.01
set grid lc rgb '#eeeeee'
unset key
unset colorbox
set title 'hip.stiffness = 0.065 N*m/rad'
plot 'needle_neighbourhood.png.dat' index 0 using ($3==0?$1:NaN):2 with points pt 2 ps 1.2 lc rgb '#999999', \
     '' index 0 using ($3==1?$1:NaN):2 with points pt 1 ps 1.2 lc rgb 'black', \
     '' index 0 using ($3==2?$1:NaN):2:4 with points pt 6 ps 1.4 lw 1.5 lc palette, \
     '' index 0 using ($3>=3?$1:NaN):2:4 with points pt 5 ps 1.8 lc palette, \
     '' index 0 using ($3==4?$1:NaN):2 with points pt 3 ps 2.4 lw 2 lc rgb 'black'
unset colorbox
set title 'hip.stiffness = 0.0675 N*m/rad'
plot 'needle_neighbourhood.png.dat' index 1 using ($3==0?$1:NaN):2 with points pt 2 ps 1.2 lc rgb '#999999', \
     '' index 1 using ($3==1?$1:NaN):2 with points pt 1 ps 1.2 lc rgb 'black', \
     '' index 1 using ($3==2?$1:NaN):2:4 with points pt 6 ps 1.4 lw 1.5 lc palette, \
     '' index 1 using ($3>=3?$1:NaN):2:4 with points pt 5 ps 1.8 lc palette, \
     '' index 1 using ($3==4?$1:NaN):2 with points pt 3 ps 2.4 lw 2 lc rgb 'black'
set colorbox
set title 'hip.stiffness = 0.07 N*m/rad'
plot 'needle_neighbourhood.png.dat' index 2 using ($3==0?$1:NaN):2 with points pt 2 ps 1.2 lc rgb '#999999', \
     '' index 2 using ($3==1?$1:NaN):2 with points pt 1 ps 1.2 lc rgb 'black', \
     '' index 2 using ($3==2?$1:NaN):2:4 with points pt 6 ps 1.4 lw 1.5 lc palette, \
     '' index 2 using ($3>=3?$1:NaN):2:4 with points pt 5 ps 1.8 lc palette, \
     '' index 2 using ($3==4?$1:NaN):2 with points pt 3 ps 2.4 lw 2 lc rgb 'black'
unset colorbox
set title 'hip.stiffness = 0.0725 N*m/rad'
plot 'needle_neighbourhood.png.dat' index 3 using ($3==0?$1:NaN):2 with points pt 2 ps 1.2 lc rgb '#999999', \
     '' index 3 using ($3==1?$1:NaN):2 with points pt 1 ps 1.2 lc rgb 'black', \
     '' index 3 using ($3==2?$1:NaN):2:4 with points pt 6 ps 1.4 lw 1.5 lc palette, \
     '' index 3 using ($3>=3?$1:NaN):2:4 with points pt 5 ps 1.8 lc palette, \
     '' index 3 using ($3==4?$1:NaN):2 with points pt 3 ps 2.4 lw 2 lc rgb 'black'
unset colorbox
set title 'hip.stiffness = 0.075 N*m/rad (the needle: x marks (0.06, 0.20))'
plot 'needle_neighbourhood.png.dat' index 4 using ($3==0?$1:NaN):2 with points pt 2 ps 1.2 lc rgb '#999999', \
     '' index 4 using ($3==1?$1:NaN):2 with points pt 1 ps 1.2 lc rgb 'black', \
     '' index 4 using ($3==2?$1:NaN):2:4 with points pt 6 ps 1.4 lw 1.5 lc palette, \
     '' index 4 using ($3>=3?$1:NaN):2:4 with points pt 5 ps 1.8 lc palette, \
     '' index 4 using ($3==4?$1:NaN):2 with points pt 3 ps 2.4 lw 2 lc rgb 'black', '-' using 1:2 with points pt 6 ps 3.5 lw 2 lc rgb 'black'
0.06 0.2
e
set colorbox
set title 'hip.stiffness = 0.0775 N*m/rad'
plot 'needle_neighbourhood.png.dat' index 5 using ($3==0?$1:NaN):2 with points pt 2 ps 1.2 lc rgb '#999999', \
     '' index 5 using ($3==1?$1:NaN):2 with points pt 1 ps 1.2 lc rgb 'black', \
     '' index 5 using ($3==2?$1:NaN):2:4 with points pt 6 ps 1.4 lw 1.5 lc palette, \
     '' index 5 using ($3>=3?$1:NaN):2:4 with points pt 5 ps 1.8 lc palette, \
     '' index 5 using ($3==4?$1:NaN):2 with points pt 3 ps 2.4 lw 2 lc rgb 'black'
unset colorbox
set title 'hip.stiffness = 0.08 N*m/rad'
plot 'needle_neighbourhood.png.dat' index 6 using ($3==0?$1:NaN):2 with points pt 2 ps 1.2 lc rgb '#999999', \
     '' index 6 using ($3==1?$1:NaN):2 with points pt 1 ps 1.2 lc rgb 'black', \
     '' index 6 using ($3==2?$1:NaN):2:4 with points pt 6 ps 1.4 lw 1.5 lc palette, \
     '' index 6 using ($3>=3?$1:NaN):2:4 with points pt 5 ps 1.8 lc palette, \
     '' index 6 using ($3==4?$1:NaN):2 with points pt 3 ps 2.4 lw 2 lc rgb 'black'
unset colorbox
set title 'hip.stiffness = 0.0825 N*m/rad'
plot 'needle_neighbourhood.png.dat' index 7 using ($3==0?$1:NaN):2 with points pt 2 ps 1.2 lc rgb '#999999', \
     '' index 7 using ($3==1?$1:NaN):2 with points pt 1 ps 1.2 lc rgb 'black', \
     '' index 7 using ($3==2?$1:NaN):2:4 with points pt 6 ps 1.4 lw 1.5 lc palette, \
     '' index 7 using ($3>=3?$1:NaN):2:4 with points pt 5 ps 1.8 lc palette, \
     '' index 7 using ($3==4?$1:NaN):2 with points pt 3 ps 2.4 lw 2 lc rgb 'black'
set colorbox
set title 'hip.stiffness = 0.085 N*m/rad'
plot 'needle_neighbourhood.png.dat' index 8 using ($3==0?$1:NaN):2 with points pt 2 ps 1.2 lc rgb '#999999', \
     '' index 8 using ($3==1?$1:NaN):2 with points pt 1 ps 1.2 lc rgb 'black', \
     '' index 8 using ($3==2?$1:NaN):2:4 with points pt 6 ps 1.4 lw 1.5 lc palette, \
     '' index 8 using ($3>=3?$1:NaN):2:4 with points pt 5 ps 1.8 lc palette, \
     '' index 8 using ($3==4?$1:NaN):2 with points pt 3 ps 2.4 lw 2 lc rgb 'black'
unset multiplot
