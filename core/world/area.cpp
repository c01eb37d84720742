// (area under construction)
