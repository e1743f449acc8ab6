"""Static loaded tooth contact: flank compliance, local contact law, LTCA, mesh stiffness."""
