# stub, replaced below
