"""Configuration: typed YAML with errors naming the field (`yaml_schema`) and the one set
of field validators (`validators`)."""
