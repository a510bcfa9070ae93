---mera.fx:O[1, 2[]
'---mlx.af: [1, 2[]
T_BS:1, 0]}
