   St5ctypeIcE-----)-------AML:1.0
# Ge0
S-------AML:1.0
# Ge0
System.edge_sc-uuuuuuuuuuuuuuuuuuuuuuuõuuuuL:timystem.edge_sc-uuuuuuuuuuuuuuuuuuuuuuuõuuuuL:tim1.761871143