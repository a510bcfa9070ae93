Camera.fx: 1
Åž’šra.fy: [1, 2]
T_BS: {rows: 4, : adat[1, 0]}
