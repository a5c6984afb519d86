"""Reasoning questions for Knife."""

from affsim.instructions.types import Question as Q

QUESTIONS = {
    "grasp": (
        Q("Where should I hold this knife so I don't slice my palm?",
          "Which part of the knife keeps my hand safely away from the sharp edge?"),
        Q("I'm handing this knife to my friend; which part should I offer them to take?",
          "Passing the knife to someone safely, what part do I hold out toward them?"),
        Q("My hands are wet and greasy; where on the knife do I hold it firmly so it doesn't slip?",
          "With slippery fingers, which part of the knife should I clench to keep it from "
          "sliding?"),
        Q("A robot must pick up this kitchen knife from the counter; which part should its gripper "
          "close on?",
          "For a robot picking the knife up off the worktop, where should the gripper take it?"),
        Q("Which part of the knife was designed to fit comfortably in my fist?",
          "What part of the knife is shaped for my fingers to curl around?"),
        Q("Teaching a child to use a butter knife, where should I tell them to hold it?",
          "Showing a kid how to handle a table knife, which part should their fingers go on?"),
        Q("The knife fell into the soapy dishwater; which part do I reach for to fish it out "
          "safely?",
          "A knife is hidden in the sudsy sink; which part is safe to take it out by?"),
        Q("Which part of the knife do I hold while sharpening it on a whetstone?",
          "Sharpening the knife on a stone, where is my hand holding it?"),
        Q("Where do I hold the knife when putting it back into the knife block?",
          "Sliding the knife back into its wooden block, which part stays in my hand?"),
        Q("Which part of this knife gets warm from my hand after an hour of prepping vegetables?",
          "After a long session chopping veggies, which part of the knife has my hand heated up?"),
    ),
    "cut": (
        Q("I'm slicing tomatoes for a salad; which part of the knife goes through them?",
          "To make tomato slices for the salad, what part of the knife does the work?"),
        Q("Which part of the knife should I sharpen when it struggles to get through an onion?",
          "The knife squashes onions instead of slicing them; what part needs honing?"),
        Q("Carving the Sunday roast, which part of the knife do I draw across the meat?",
          "When I carve the roast, what part of the knife saws back and forth through it?"),
        Q("To take the fat off this steak, which part of the knife should glide under it?",
          "Removing the fatty strip from the steak, what part of the knife slides beneath it?"),
        Q("Chopping herbs finely, which part of the knife rocks up and down on the board?",
          "When mincing parsley, what part of the knife rocks against the chopping board?"),
        Q("A robot needs to halve an apple; which part of the knife should meet the fruit?",
          "To split an apple in two, what part of the knife should the robot bring down on it?"),
        Q("My slices come out ragged; which part of the knife should I check for nicks?",
          "The knife is tearing food instead of slicing it; which part might be chipped?"),
        Q("Which part of this knife is dangerous to run my thumb along lengthwise?",
          "Where on the knife would I get hurt sliding a finger along it from end to end?"),
        Q("Serving a birthday cake, which part of the knife sinks down through the layers?",
          "When I portion out the cake, what part of the knife goes down through the sponge?"),
        Q("To snip a piece of kitchen string with this knife, which part should I draw against it?",
          "If I want to sever a length of twine with the knife, what part should meet it?"),
    ),
    "stab": (
        Q("I want to poke holes in the plastic film over my microwave meal; which part of the "
          "knife do I use?",
          "To pierce the plastic cover of a ready meal, what part of the knife goes in?"),
        Q("Is the baked potato done? Which part of the knife should I push into it to check?",
          "To test whether the potato is cooked through, what part of the knife should I insert?"),
        Q("Which part of the knife do I use to prick the skins of sausages before grilling?",
          "Before the sausages go on the grill, what part of the knife makes little holes in "
          "them?"),
        Q("The blister pack is too tough to tear; which part of the knife should make the first "
          "hole?",
          "Stiff plastic packaging won't rip; what part of the knife should break into it first?"),
        Q("Which part of the knife should point at the floor when I walk around the kitchen with "
          "it?",
          "Carrying the knife across a busy kitchen, which part must face downward for safety?"),
        Q("I'm making little steam vents in a pie crust; which part of the knife makes them?",
          "To let steam escape from the pie, what part of the knife pokes small holes in the top?"),
        Q("Which part of the knife do I use to dig the eye out of a potato?",
          "Removing a bad spot from a potato, what part of the knife digs it out?"),
        Q("To spear an olive from the jar with this knife, which part do I jab it with?",
          "To skewer an olive out of the jar, what part of the knife goes into it?"),
        Q("A robot must pierce a coconut's soft eye; which part of the knife should go in first?",
          "For a robot making a hole in a coconut, what part of the knife leads the way?"),
        Q("To break the foil seal on a new jar of coffee, which part of the knife do I push "
          "through?",
          "The coffee jar has a foil seal; what part of the knife punches through it?"),
    ),
}
