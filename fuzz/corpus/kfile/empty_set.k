*KEYWORD
$ fuzz seed
*NODE
       1             0.0             0.0             0.0
       2             0.5             0.0             0.0
       3             1.0             0.0             0.0
       4             0.0             0.5             0.0
       5             0.5             0.5             0.0
       6             1.0             0.5             0.0
       7             0.0             0.0             0.5
       8             0.5             0.0             0.5
       9             1.0             0.0             0.5
      10             0.0             0.5             0.5
      11             0.5             0.5             0.5
      12             1.0             0.5             0.5
*ELEMENT_SOLID
       1       1       1       2       5       4       7       8      11      10
       2       1       2       3       6       5       8       9      12      11
*SET_NODE_LIST_TITLE
left
         1
         1         7         4        10
*SET_NODE_LIST_TITLE
empty
         2
*END
